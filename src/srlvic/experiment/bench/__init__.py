"""``srlvic bench``: how fast the control tick and the simulation are, against targets and anchors.

On the default configuration (the bundled normative gait, 2 kHz physics, 1 kHz control) it measures

- one control tick of each controller (IIC low, IIC high, VIC with the rule-based phase source,
  VIC with the network phase source when that module and its model load), timed one by one on the
  measurement stream of the controller's own closed-loop run: median and 99th percentile [µs];
  VIC also on that stream with a synthetic foot force, so that its phase changes, the schedule
  moves and the guard works as in walking with ground contact;
- one plant step (one control period of physics: torque saturation, ``substeps`` physics steps,
  contact) with the compiled kernel and with the Pinocchio path [µs];
- the real-time factor (simulated seconds per wall second) of a closed-loop run of each controller
  (sensors, controller, plant, logging: :func:`srlvic.sim.runner.simulate`);
- the wall time and peak memory (``ru_maxrss`` of the child process, from ``os.wait4``) of the
  default ``srlvic simulate`` (three 120 s runs, figures and all) run end to end in a child
  process, with the numba cache warm (and, with ``--cold``, with an empty numba cache);
- two anchors on the same prescribed-torso SRL, the same torso trajectory, reference and steps:
  a bare loop of Pinocchio calls (crba, rnea, frame Jacobian, contact, semi-implicit Euler) with a
  PD controller — the floor of a Python path on Pinocchio — and MuJoCo's native ``mj_step`` of an
  MJCF of the same SRL (torso as a mocap body moved along the trajectory) with the same PD.

The process (and the child) is pinned to one core. Results print as tables and go to a JSON file
with the machine's description and the load average, so that two runs can be compared
(``--compare OLD.json``).
"""

from srlvic.experiment.bench.anchors import PDGains, mjcf, mujoco_anchor, pinocchio_anchor
from srlvic.experiment.bench.machine import BUDGETS, SCHEMA, TARGETS, Budget, latency_stats, machine
from srlvic.experiment.bench.measure import (
    closed_loop,
    controllers,
    default_prepared,
    end_to_end,
    measurement_stream,
    plant_latency,
    tick_latency,
)
from srlvic.experiment.bench.report import compare_table, evaluate_targets, ratios, tables
from srlvic.experiment.bench.suite import default_out, run

__all__ = [
    "BUDGETS",
    "SCHEMA",
    "TARGETS",
    "Budget",
    "PDGains",
    "closed_loop",
    "compare_table",
    "controllers",
    "default_out",
    "default_prepared",
    "end_to_end",
    "evaluate_targets",
    "latency_stats",
    "machine",
    "measurement_stream",
    "mjcf",
    "mujoco_anchor",
    "pinocchio_anchor",
    "plant_latency",
    "ratios",
    "run",
    "tables",
    "tick_latency",
]
