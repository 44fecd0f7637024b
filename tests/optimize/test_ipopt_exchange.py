"""Ipopt on the rows near each record's low points, exchanged until every row holds
(optimize.ipopt_exchange), against Ipopt on every row."""
import casadi as ca
import numpy as np

from optimize.ipopt_exchange import RowExchangeIpopt

OPTIONS = {"print_level": 0, "sb": "yes", "tol": 1e-9, "hessian_approximation": "limited-memory", "max_iter": 500}


def _problem():
    """max x + y subject to 200 sampled rows a_k x + b_k y <= 1 whose low points at the start
    (x = y = 0: every margin 1, one flat plateau) are not the rows that bind at the optimum."""
    z = ca.MX.sym("z", 2)
    k = np.arange(200)
    a = 1.0 + 0.5 * np.sin(0.05 * k)
    b = 1.0 + 0.5 * np.cos(0.031 * k + 1.0)
    g = ca.mtimes(ca.DM(np.column_stack([a, b])), z)
    return {"x": z, "f": -(z[0] + z[1]), "g": g}, dict(x0=[0.0, 0.0], lbx=[0.0, 0.0], ubx=[10.0, 10.0],
                                                        lbg=np.full(200, -np.inf), ubg=np.ones(200))


def test_the_exchange_reaches_ipopts_optimum_on_every_row():
    nlp, args = _problem()
    full = ca.nlpsol("full", "ipopt", nlp, {"ipopt": OPTIONS, "print_time": False})(**args)
    exchange = RowExchangeIpopt(nlp, OPTIONS, [slice(0, 200)])
    answer = exchange(**args)
    stats = exchange.stats()
    assert stats["success"] and stats["exchanges"] >= 1  # the start's low points were not enough
    assert stats["rows_in_subproblem"] < 200
    assert np.max(answer["g"]) <= 1.0 + 1e-6  # checked on every row
    assert np.allclose(answer["x"], np.asarray(full["x"]).ravel(), atol=1e-6)
    assert abs(answer["f"] - float(full["f"])) < 1e-6
    assert len(answer["lam_g"]) == 200 and np.count_nonzero(answer["lam_g"]) >= 1
