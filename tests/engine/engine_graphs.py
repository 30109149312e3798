"""Graphs shared by several engine test modules (imported by name: pytest puts this
folder on ``sys.path``), with the parameter values their hand answers use."""

from __future__ import annotations

import featherbond.bondgraph as fb

M, K0, KP, KD = 2.0, 1.0, 7.0, 4.0  # mass, plant spring, P gain, D gain
CAP, IND, RES = 0.5, 0.2, 1.5
K, A, R_, CB = 2.0, 0.5, 1.0, 1.0


def mass_on_spring() -> fb.BondGraph:
    """A mass ``M`` on a spring ``K0`` pushed by a force input ``F``; output ``x`` is the
    spring's displacement (the mass's position), ``v`` the mass's velocity."""
    g = fb.BondGraph("plant")
    g.add(fb.MSe("F"))
    g.add(fb.One("v"))
    g.add(fb.I("m", M))
    g.add(fb.C("k", 1.0 / K0, initial=1.0))
    g.connect("F", "v")
    g.connect("v", "m")
    g.connect("v", "k")
    g.output("x", "k.q")
    g.output("vel", "m.f")
    return g


def capacitor_across_a_voltage_input() -> fb.BondGraph:
    """V -> 0 -> (C, 1 -> (L, R)): the C is in derivative causality, e_C = V(t)."""
    g = fb.BondGraph("cv")
    g.input("V", 0.0)
    g.add(fb.MSe("src", input="V"))
    g.add(fb.Zero("N"))
    g.add(fb.C("C", CAP))
    g.add(fb.One("S"))
    g.add(fb.I("L", IND))
    g.add(fb.R("R", RES))
    g.connect("src", "N")
    g.connect("N", "C")
    g.connect("N", "S")
    g.connect("S", "L")
    g.connect("S", "R")
    g.output("i_src", "src.f")
    g.output("q_c", "C.q")
    return g


def chemostat() -> fb.BondGraph:
    """An Se holds the potential mu = a t of species A (e = log(k q)); a reaction r
    carries it into a linear store B."""
    g = fb.BondGraph("chemo")
    g.parameter("k", K)
    g.parameter("a", A)
    g.add(fb.Se("mu", "a*t"))
    g.add(fb.Zero("J"))
    g.add(fb.C("A", law="log(k*q)"))
    g.add(fb.One("S"))
    g.add(fb.R("r", R_))
    g.add(fb.C("B", CB))
    g.connect("mu", "J")
    g.connect("J", "A")
    g.connect("J", "S")
    g.connect("S", "r")
    g.connect("S", "B")
    g.output("qA", "A.q")
    g.output("fA", "A.f")
    g.output("f_source", "mu.f")
    return g
