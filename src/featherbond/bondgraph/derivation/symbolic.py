"""Symbolic adaptors: the same derivation on CasADi ``SX`` (numeric core) or SymPy
(printing)."""

from __future__ import annotations

from typing import Any

from ..expr import Backend, casadi_backend, sympy_backend


class _Sym:
    """Operations the derivation needs from a symbolic library."""

    def __init__(self, backend: Backend):
        self.backend = backend

    def sym(self, name: str) -> Any:
        raise NotImplementedError

    def vec(self, items: list[Any]) -> Any:
        raise NotImplementedError

    def jacobian(self, f: Any, x: Any) -> Any:
        raise NotImplementedError

    def depends_on(self, f: Any, x: Any) -> bool:
        raise NotImplementedError

    def solve(self, a: Any, b: Any) -> Any:
        raise NotImplementedError

    def substitute(self, f: Any, x: Any, v: Any) -> Any:
        raise NotImplementedError

    def mtimes(self, a: Any, b: Any) -> Any:
        raise NotImplementedError

    def entries(self, v: Any) -> list[Any]:
        raise NotImplementedError

    def matrix(self, rows: list[list[Any]]) -> Any:
        raise NotImplementedError


class _CasadiSym(_Sym):
    def __init__(self) -> None:
        super().__init__(casadi_backend())
        import casadi as ca

        self.ca = ca

    def sym(self, name: str) -> Any:
        return self.ca.SX.sym(name)

    def vec(self, items: list[Any]) -> Any:
        if not items:
            return self.ca.SX(0, 1)
        return self.ca.vertcat(*[self.ca.SX(i) if isinstance(i, (int, float)) else i
                                 for i in items])

    def jacobian(self, f: Any, x: Any) -> Any:
        return self.ca.jacobian(f, x)

    def depends_on(self, f: Any, x: Any) -> bool:
        if x.numel() == 0 or f.numel() == 0:
            return False
        return bool(self.ca.depends_on(f, x))

    def solve(self, a: Any, b: Any) -> Any:
        return self.ca.solve(a, b)

    def substitute(self, f: Any, x: Any, v: Any) -> Any:
        if x.numel() == 0:
            return f
        return self.ca.substitute(f, x, v)

    def mtimes(self, a: Any, b: Any) -> Any:
        return self.ca.mtimes(a, b)

    def entries(self, v: Any) -> list[Any]:
        return [v[i] for i in range(v.numel())]

    def matrix(self, rows: list[list[Any]]) -> Any:
        ca = self.ca
        return ca.vertcat(*[ca.horzcat(*[ca.SX(x) if isinstance(x, (int, float)) else x
                                         for x in r]) for r in rows])


class _SympySym(_Sym):
    def __init__(self) -> None:
        super().__init__(sympy_backend())
        import sympy as sp

        self.sp = sp

    def sym(self, name: str) -> Any:
        return self.sp.Symbol(name)

    def vec(self, items: list[Any]) -> Any:
        return self.sp.Matrix([self.sp.sympify(i) for i in items]) if items \
            else self.sp.zeros(0, 1)

    def jacobian(self, f: Any, x: Any) -> Any:
        if len(x) == 0:
            return self.sp.zeros(len(f), 0)
        return f.jacobian(x)

    def depends_on(self, f: Any, x: Any) -> bool:
        syms = set(x)
        return any(bool(e.free_symbols & syms) for e in f)

    def solve(self, a: Any, b: Any) -> Any:
        return a.LUsolve(b)

    def substitute(self, f: Any, x: Any, v: Any) -> Any:
        if len(x) == 0:
            return f
        return f.subs(dict(zip(list(x), list(v), strict=True)))

    def mtimes(self, a: Any, b: Any) -> Any:
        return a * b

    def entries(self, v: Any) -> list[Any]:
        return list(v)

    def matrix(self, rows: list[list[Any]]) -> Any:
        return self.sp.Matrix([[self.sp.sympify(x) for x in r] for r in rows])
