"""hybridc: HZD gait optimisation compiled from a YAML spec (Hereid et al. 2018). The Python API (docs/api.md):

    import hybridc
    problem = hybridc.compile("specs/rabbit.yaml")
    result = problem.solve()
"""
from .version import __version__  # noqa: F401

_API = ("compile", "load", "CompiledProblem", "Result")


def __getattr__(name):
    # the API loads numpy, CasADi and pinocchio (about 0.5 s); the command line reports a spec's typo before that
    if name in _API:
        from . import api
        return getattr(api, name)
    raise AttributeError(f"module 'hybridc' has no attribute {name!r}")
