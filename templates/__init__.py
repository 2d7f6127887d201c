"""Jinja templates of the generated C (installed as hybridc.templates)."""
