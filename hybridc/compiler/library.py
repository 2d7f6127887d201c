"""Call single generated kernels from Python (ctypes): for the tests, the simulator and debugging."""
from __future__ import annotations

import ctypes

import numpy as np

from ..symbolic.info import KernelInfo

_D = ctypes.POINTER(ctypes.c_double)
_I = ctypes.POINTER(ctypes.c_longlong)


def _dp(a):
    return a.ctypes.data_as(_D)


def _ip(a):
    return a.ctypes.data_as(_I)


class KernelLibrary:
    """A compiled library and the derived kernels (for their sizes and sparsity) it was generated from."""

    def __init__(self, path: str, kernels: dict):
        """`kernels`: name -> KernelInfo (or DerivedKernel, converted)."""
        self.path = path
        self.lib = ctypes.CDLL(path)
        self.lib.hc_work_size.restype = ctypes.c_longlong
        self.w = np.zeros(max(int(self.lib.hc_work_size()), 1))
        self.info = {name: (k if isinstance(k, KernelInfo) else KernelInfo.of(k)) for name, k in kernels.items()}

    def _prep(self, name, z, params):
        info = self.info[name]
        z = np.ascontiguousarray(z, dtype=float)
        assert z.shape == (info.n_in,), (name, z.shape)
        p = np.ascontiguousarray(params if info.n_params else [0.0], dtype=float)
        ix = np.arange(len(z), dtype=np.int64)
        return info, z, p, ix

    def eval(self, name: str, z, params=()) -> np.ndarray:
        info, z, p, ix = self._prep(name, z, params)
        out = np.zeros(info.n_out)
        getattr(self.lib, f"hc_{name}_eval")(_dp(z), _ip(ix), _dp(p), _dp(out), _dp(self.w))
        return out

    def jacobian(self, name: str, z, params=()) -> np.ndarray:
        info, z, p, ix = self._prep(name, z, params)
        nnz = len(info.jac)
        vals = np.zeros(max(nnz, 1))
        m = np.arange(max(nnz, 1), dtype=np.int64)
        getattr(self.lib, f"hc_{name}_jac")(_dp(z), _ip(ix), _dp(p), _dp(vals), _ip(m), _dp(self.w))
        jac = np.zeros((info.n_out, len(z)))
        for v, (r, c) in zip(vals, info.jac):
            jac[r, c] = v
        return jac

    def hessian(self, name: str, z, lam, params=()) -> np.ndarray:
        """Σ_k lam_k ∇² out_k as a full symmetric matrix."""
        info, z, p, ix = self._prep(name, z, params)
        lam = np.ascontiguousarray(lam, dtype=float)
        nnz = len(info.hess)
        vals = np.zeros(max(nnz, 1))
        m = np.arange(max(nnz, 1), dtype=np.int64)
        getattr(self.lib, f"hc_{name}_hess")(_dp(z), _ip(ix), _dp(p), _dp(lam), _dp(vals), _ip(m), _dp(self.w))
        h = np.zeros((len(z), len(z)))
        for v, (i, j) in zip(vals, info.hess):
            h[i, j] += v
            if i != j:
                h[j, i] += v
        return h
