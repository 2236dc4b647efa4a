"""Siconos on the plant benchmark cases, for docs/benchmarks/plant.md (run by the system Python).

Debian's ``python3-siconos`` lives in /usr/bin/python3, not in the project's venv, so this script
imports only numpy and siconos: it reads the cases (rig, initial state, forcing, duration,
sample times) as JSON, runs Siconos' Moreau-Jean time stepping (theta = 1/2, LCP at velocity
level) and its event-driven scheme (LSODAR between events, LCPs at impact and acceleration
level), and writes impact times, 1 kHz samples of q1 and run times as JSON. The model is
Eqs. (1)-(2): q = (q1, q2), mass diag(M, m), K = diag(k, 0), C = diag(c, 0), forcing
(k e + c e', 0), two unilateral constraints b -+ (q1 - q2) >= 0 with Newton's law r.
``benchmarks.plant_work_precision`` calls it when /usr/bin/python3 can import siconos.

    /usr/bin/python3 benchmarks/plant_siconos.py CASES.json OUT.json
"""

from __future__ import annotations

import json
import math
import sys
import time

import numpy as np
import siconos.kernel as sk

MOREAU_JEAN_STEPS = (1e-3, 1e-4)
EVENT_DRIVEN_RTOLS = (1e-6, 1e-8, 1e-10)


def _system(case: dict):
    """The two-mass Lagrangian system, with a time-dependent force when the case is forced."""
    M, c, k, m = case["M"], case["c"], case["k"], case["m"]
    E, omega = case["amplitude"], case["omega"]
    q1, v1, q2, v2 = case["state"]

    class ForcedLO(sk.LagrangianLinearTIDS):
        def computeFExt(self, t, fext=None):  # Siconos' virtual method, called back from C++
            force = np.array([k * E * math.sin(omega * t) + c * E * omega * math.cos(omega * t), 0])
            if fext is None:
                self.setFExtPtr(force)
            else:
                fext[:] = force

    cls = ForcedLO if E else sk.LagrangianLinearTIDS
    ds = cls([q1, q2], [v1, v2], np.diag([M, m]))
    ds.setKPtr(np.array([[k, 0.0], [0.0, 0.0]]))
    ds.setCPtr(np.array([[c, 0.0], [0.0, 0.0]]))
    if E:
        ds.setFExtPtr(np.zeros(2))
    nsds = sk.NonSmoothDynamicalSystem(0.0, case["duration"])
    nsds.insertDynamicalSystem(ds)
    interactions = []
    for H in ([[-1.0, 1.0]], [[1.0, -1.0]]):  # y = b - (q1 - q2), y = b + (q1 - q2)
        relation = sk.LagrangianLinearTIR(np.array(H), np.array([case["b"]]))
        interaction = sk.Interaction(sk.NewtonImpactNSL(case["r"]), relation)
        nsds.link(interaction, ds)
        interactions.append(interaction)
    return ds, nsds, interactions


def moreau_jean(case: dict, h: float) -> dict:
    """Fixed step h; an impact is a step whose impulse on a contact is positive after none."""
    ds, nsds, interactions = _system(case)
    simulation = sk.TimeStepping(
        nsds, sk.TimeDiscretisation(0.0, h), sk.MoreauJeanOSI(0.5), sk.LCP()
    )
    per_sample = round(case["sample_period"] / h)
    q1, impacts, active, n = [ds.q()[0]], [], [False, False], 0
    while simulation.hasNextEvent():
        simulation.computeOneStep()
        n += 1
        for index, interaction in enumerate(interactions):
            pushing = interaction.lambda_(1)[0] > 0.0
            if pushing and not active[index]:
                impacts.append(n * h)
            active[index] = pushing
        if n % per_sample == 0:
            q1.append(ds.q()[0])
        simulation.nextStep()
    return {"impact_times": impacts, "q1": q1}


def event_driven(case: dict, rtol: float) -> dict:
    """LSODAR at rtol (atol = rtol b) between events, output events at the sample times."""
    ds, nsds, _ = _system(case)
    integrator = sk.LsodarOSI()
    integrator.setTol(1, rtol, rtol * case["b"])
    simulation = sk.EventDriven(nsds, sk.TimeDiscretisation(0.0, case["sample_period"]))
    simulation.insertIntegrator(integrator)
    simulation.insertNonSmoothProblem(sk.LCP(), sk.SICONOS_OSNSP_ED_IMPACT)
    simulation.insertNonSmoothProblem(sk.LCP(), sk.SICONOS_OSNSP_ED_SMOOTH_ACC)
    events = simulation.eventsManager()
    q1, impacts = [ds.q()[0]], []
    while simulation.hasNextEvent():
        simulation.advanceToEvent()
        event = events.nextEvent()
        if event.getType() == 2:  # non-smooth event
            impacts.append(event.getDoubleTimeOfEvent())
        else:
            q1.append(ds.q()[0])
        simulation.processEvents()
    return {"impact_times": impacts, "q1": q1}


def timed(run, *args) -> dict:
    start = time.perf_counter()
    result = run(*args)
    result["seconds"] = time.perf_counter() - start
    return result


def main(argv: list[str]) -> int:
    cases_path, out_path = argv
    with open(cases_path) as f:
        cases = json.load(f)
    results = []
    for case in cases:
        for h in MOREAU_JEAN_STEPS:
            row = timed(moreau_jean, case, h)
            results.append(
                {
                    "case": case["name"],
                    "method": "Siconos Moreau-Jean theta=1/2",
                    "setting": f"h {h:.0e} s",
                    **row,
                }
            )
        for rtol in EVENT_DRIVEN_RTOLS:
            row = timed(event_driven, case, rtol)
            results.append(
                {
                    "case": case["name"],
                    "method": "Siconos event-driven LSODAR",
                    "setting": f"rtol {rtol:.0e}",
                    **row,
                }
            )
        print(f"{case['name']}: done", file=sys.stderr, flush=True)
    with open(out_path, "w") as f:
        json.dump({"siconos": sk.__name__, "results": results}, f)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
