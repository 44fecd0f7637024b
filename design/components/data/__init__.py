"""Catalogue tables (CSV) of buyable parts; each file's header gives its source, readings and units."""
