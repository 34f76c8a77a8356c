"""Median µs per call of the WAM Jacobian and its Hessian ∂J/∂q, four ways, on a DH-built plant.

    PYTHONPATH=. python scripts/benchmarks/kinematics.py [--calls 2000]

Rows: Drake's Jacobian (SetPositions + CalcJacobianSpatialVelocity + column selection), the
closed-form Hessian from those columns (``revolute_chain_hessian``, on top of the Jacobian),
Drake AutoDiff dJ/dq (``plant.ToAutoDiffXd()``, including the gradient extraction), and central
finite differences of the Drake Jacobian (2n Jacobians). Ratios are to the Drake Jacobian.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from pydrake.autodiffutils import ExtractGradient, InitializeAutoDiff
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from dexter_drake.control.fields import ChainKinematics, revolute_chain_hessian
from dexter_drake.dexter import dh
from dexter_drake.dexter.dh_plant import add_dh_chain


def median_us(f, calls: int, repeats: int = 7) -> float:
    """Median over ``repeats`` batches of the mean time of ``calls`` calls of f, in µs."""
    f()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            f()
        times.append((time.perf_counter() - start) / calls * 1e6)
    return float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=2000)
    args = parser.parse_args()

    plant = MultibodyPlant(0.0)
    chain = add_dh_chain(plant, dh.WAM_DH, plant.world_frame(), "wam")
    plant.Finalize()
    context = plant.CreateDefaultContext()
    kin = ChainKinematics(plant, chain.flange_frame, chain.joints)
    n = kin.num_joints
    q = np.random.default_rng(0).uniform(dh.WAM_Q_MIN, dh.WAM_Q_MAX)

    def drake_jacobian():
        plant.SetPositions(context, q)
        return kin.jacobian(context)

    J = drake_jacobian()

    def closed_form_hessian():
        return revolute_chain_hessian(J)

    plant_ad = plant.ToAutoDiffXd()
    context_ad = plant_ad.CreateDefaultContext()
    frame_ad = plant_ad.GetFrameByName(chain.flange_frame.name(), chain.model_instance)
    world_ad = plant_ad.world_frame()
    kv = JacobianWrtVariable.kV

    def autodiff_hessian():
        plant_ad.SetPositions(context_ad, InitializeAutoDiff(q))
        J_ad = plant_ad.CalcJacobianSpatialVelocity(
            context_ad, kv, frame_ad, np.zeros(3), world_ad, world_ad
        )
        dJ = ExtractGradient(J_ad.reshape(-1, order="F"))  # (6n, n): row 6j + a is J[a, j]
        return dJ.reshape(n, 6, n).transpose(2, 1, 0)  # [i, a, j] = ∂J[a, j]/∂q_i

    h = 1e-6

    def finite_difference_hessian():
        H = np.empty((n, 6, n))
        for i in range(n):
            dq = np.zeros(n)
            dq[i] = h
            plant.SetPositions(context, q + dq)
            J_plus = kin.jacobian(context)
            plant.SetPositions(context, q - dq)
            H[i] = (J_plus - kin.jacobian(context)) / (2 * h)
        return H

    H = closed_form_hessian()
    assert np.allclose(autodiff_hessian(), H, atol=1e-12), "AutoDiff disagrees with closed form"
    assert np.allclose(finite_difference_hessian(), H, atol=1e-8), "differences disagree"

    rows = [
        ("Drake Jacobian (SetPositions + CalcJacobianSpatialVelocity)", drake_jacobian),
        ("closed-form Hessian from J (beyond the Jacobian)", closed_form_hessian),
        ("Drake AutoDiff dJ/dq (SetPositions + Jacobian + gradient)", autodiff_hessian),
        (f"central finite differences of J ({2 * n} Jacobians)", finite_difference_hessian),
    ]
    results = [(name, median_us(f, args.calls)) for name, f in rows]
    base = results[0][1]
    print(f"WAM, n = {n} joints, median of 7 batches of {args.calls} calls")
    print(f"{'method':<62} {'µs/call':>9} {'× Jacobian':>11}")
    for name, us in results:
        print(f"{name:<62} {us:>9.2f} {us / base:>11.2f}")


if __name__ == "__main__":
    main()
