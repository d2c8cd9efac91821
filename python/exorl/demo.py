"""`exorl demo`: a short simulation that shows the physics working, printed as a table."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

import exorl


@dataclass
class DemoOptions:
    """Stand, then track the reference squat with plain PD, printing ground reaction forces and CoP."""

    seconds: float = field(default=4.0, metadata={"help": "simulated seconds of the squat part"})
    config: str = field(default="case1", metadata={"help": "environment preset"})


def run(opts: DemoOptions) -> int:
    """Runs the demo and prints one line every 0.5 s."""
    info = exorl.model_info(opts.config)
    weight = info["total_mass"] * 9.81
    print(f"exoskeleton: {info['total_mass']:.1f} kg, {info['dof']} DoF, weight {weight:.1f} N")
    for motion in ("stand", "squat"):
        env = exorl.make_vec(opts.config, num_envs=1, seed=0, motion=motion, randomization="none",
                             action_mode="residual", rsi=False)
        env.reset(seed=0)
        steps = int(round(opts.seconds * 30))
        print(f"\n{motion} under PD tracking of the reference ({opts.seconds:.1f} s)")
        print(f"{'t (s)':>6} {'GRF z (N)':>10} {'GRF/mg':>7} {'CoP L lat/fwd (mm)':>19} {'CoP R lat/fwd (mm)':>19} {'pelvis z (m)':>12}")
        for t in range(steps):
            _, _, term, _, i = env.step(np.zeros((1, 8), np.float32))
            if (t + 1) % 15 == 0 or term[0]:
                fz = float(i["sensor_forces"][0, :, :, 2].sum())
                cl, cr = i["cop"][0] * 1000
                print(f"{(t + 1) / 30:6.2f} {fz:10.1f} {fz / weight:7.3f} {cl[0]:+9.1f} {cl[1]:+8.1f} {cr[0]:+9.1f} {cr[1]:+8.1f} {i['pelvis_pos'][0, 2]:12.3f}")
            if term[0]:
                print("fell")
                break
        env.close()
    return 0
