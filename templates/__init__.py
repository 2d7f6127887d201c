"""Jinja templates of the generated C, the starting spec and the report (installed as hybridc.templates)."""
