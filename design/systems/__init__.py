"""The three published systems (SMSP, flexible joint, forwarder cabin): models and simulations."""
