#!/usr/bin/env python3
"""The paper model's closed loop in Python, side by side with rip, in one run.

Simulates examples/paper-rip.toml's plant (Furuta pendulum of Cazzolato & Prime, DC motor with
back-EMF, Coulomb/breakaway friction, 5 A bridge current limit, 12-bit potentiometer with noise) and
its controller (error = 2048 - pot, ±114-count gate with automatic re-arm, positional PID with clamp
anti-windup and bumpless start, H-bridge with 60 % dead-zone compensation) for 60 s at the 10 ms
period, three ways:

  1. scipy.integrate.solve_ivp (RK45) once per control period (zero-order hold on the voltage);
  2. a plain NumPy RK4 loop with 10 substeps per period, as rip does;
  3. rip itself, in-process (rip-model's `sim_timing` example: best of 20 runs, model loading left
     out as the peers leave out Python's start-up), and as a whole `rip sim ... --json` process
     (start-up, parsing and elaboration included: a lower bound on the ratio).

It prints wall times, plant steps per second (RK4 substeps: 60 s / 10 ms x 10 = 60 000) and the
ratio of rip against the faster Python peer. The plant's parameters are the SI values of
examples/paper-rip.toml; the script checks them against `rip analyze --json` (A and B must agree)
so the peers integrate the same plant.

Usage: pip install scipy numpy
       cargo build --release && cargo build --release -p rip-model --example sim_timing
       python3 benches/peers/sim_peer.py [--rip PATH] [--timing PATH]
"""

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

ROOT = Path(__file__).resolve().parents[2]
MODEL = ROOT / "examples" / "paper-rip.toml"

# --- the plant of examples/paper-rip.toml, SI ------------------------------------------------
G = 9.81
L1, M1, COM1, J1 = 0.15, 0.5, 0.0, (5e-5, 5.18e-3, 5.18e-3)
M2, COM2, J2 = 0.2, 0.15, (7.9e-6, 1.5e-3, 1.5e-3)
B1, B2 = 1e-3, 1e-4
RA, KT, KV, N = 5.0, 0.5, 0.5, 1.0
COULOMB, BREAKAWAY, J_ROTOR = 0.225, 0.25, 3e-4
SUPPLY, I_LIMIT, F_PWM, DEAD_TIME = 24.0, 5.0, 20e3, 12.4e-6
VOLTS_PER_RAD, ZERO_V, ADC_RANGE, BITS, NOISE_V = 3.0 / (2 * math.pi), 1.5, 3.0, 12, 1.5e-3
STICK_VELOCITY = 1e-3

# --- the controller ---------------------------------------------------------------------------
PERIOD = 0.01
SETPOINT, GATE_LIMIT = 2048.0, 114.0
KP, KI, KD, OUT_MIN, OUT_MAX = 1.0, 10.0, 8e-10, -1.0, 1.0  # the paper's 100, 1000, 8e-8 in % -> SI
MIN_DUTY, MAX_DUTY, DEADBAND = 0.6, 1.0, 0.0

ARM_INERTIA = J1[2] + J_ROTOR + M1 * COM1**2 + M2 * L1**2
PEND_YY = J2[1] + M2 * COM2**2
PEND_XX = J2[0]
COUPLING = M2 * L1 * COM2
PEND_INERTIA = J2[2] + M2 * COM2**2
PEND_DIFF = M2 * COM2**2 + J2[1] - J2[0]
GRAVITY_TORQUE = G * M2 * COM2
DEAD_DUTY = 2 * DEAD_TIME * F_PWM


def derivative(x, volts):
    """dx/dt of [theta1, theta1_dot, theta2, theta2_dot] under a held bridge voltage (NumPy)."""
    w1, th2, w2 = x[1], x[2], x[3]
    s, c = np.sin(th2), np.cos(th2)
    s2 = 2 * s * c
    m11 = ARM_INERTIA + PEND_YY * s * s + PEND_XX * c * c
    m12 = COUPLING * c
    m22 = PEND_INERTIA
    h1 = -COUPLING * s * w2 * w2 + w1 * w2 * s2 * PEND_DIFF + B1 * w1
    h2 = -0.5 * w1 * w1 * s2 * PEND_DIFF + B2 * w2 + GRAVITY_TORQUE * s
    emf = KV * N * w1
    v = np.clip(volts, emf - I_LIMIT * RA, emf + I_LIMIT * RA)
    tau = N * KT * (v - emf) / RA
    # Stick-slip: near rest, hold the arm if friction can.
    acc2_held = -h2 / m22
    hold = m12 * acc2_held + h1 - tau
    if abs(w1) <= STICK_VELOCITY and abs(hold) <= BREAKAWAY:
        return np.array([w1, 0.0, w2, acc2_held])
    friction = -math.copysign(COULOMB, w1) if abs(w1) > STICK_VELOCITY else math.copysign(COULOMB, hold)
    r1, r2 = tau + friction - h1, -h2
    det = m11 * m22 - m12 * m12
    return np.array([w1, (m22 * r1 - m12 * r2) / det, w2, (m11 * r2 - m12 * r1) / det])


def linearisation():
    """A and B about upright, by central differences of `derivative` without friction."""
    global COULOMB, BREAKAWAY
    saved = COULOMB, BREAKAWAY
    COULOMB, BREAKAWAY = 0.0, 0.0
    x0 = np.array([0.0, 0.0, math.pi, 0.0])
    a = np.zeros((4, 4))
    for j in range(4):
        h = 1e-6
        up, down = x0.copy(), x0.copy()
        up[j] += h
        down[j] -= h
        a[:, j] = (derivative(up, 0.0) - derivative(down, 0.0)) / (2 * h)
    b = (derivative(x0, 1e-6) - derivative(x0, -1e-6)) / 2e-6
    COULOMB, BREAKAWAY = saved
    return a, b


class Controller:
    """The paper's diagram: error, gate (auto re-arm), positional PID (clamp), H-bridge."""

    def __init__(self):
        self.acc = 0.0
        self.d1 = 0.0
        self.primed = False
        self.tripped = False

    def step(self, counts):
        e = SETPOINT - counts
        if not self.tripped:
            self.tripped = abs(e) > GATE_LIMIT
        elif abs(e) < GATE_LIMIT:
            self.tripped = False
        armed = not self.tripped
        if not armed:
            self.acc, self.primed, self.d1 = 0.0, False, e
            return 0.0
        if not self.primed:
            self.d1 = e
        self.primed = True
        inc = KI * PERIOD * e
        unsat = KP * e + self.acc + inc + KD * (e - self.d1) / PERIOD
        u = min(max(unsat, OUT_MIN), OUT_MAX)
        excess = unsat - u
        if excess * inc > 0:
            if abs(excess) < abs(inc):
                self.acc += inc - excess
        else:
            self.acc += inc
        self.d1 = e
        m = abs(u)
        if m <= DEADBAND:
            return 0.0
        duty = MIN_DUTY + (MAX_DUTY - MIN_DUTY) * min(m, 1.0)
        return math.copysign(SUPPLY * max(duty - DEAD_DUTY, 0.0), u)


def sample(x, rng):
    tilt = (x[2] - math.pi + math.pi) % (2 * math.pi) - math.pi
    v = min(max(ZERO_V + tilt * VOLTS_PER_RAD + rng.standard_normal() * NOISE_V, 0.0), ADC_RANGE)
    full = 2.0**BITS
    return min(max(round(v / ADC_RANGE * full), 0.0), full - 1)


def run(integrate, duration=60.0, tilt0=math.radians(2.0), seed=1):
    rng = np.random.default_rng(seed)
    ctl = Controller()
    x = np.array([0.0, 0.0, math.pi + tilt0, 0.0])
    upright = None
    for k in range(round(duration / PERIOD)):
        t = k * PERIOD
        tilt = (x[2] - math.pi + math.pi) % (2 * math.pi) - math.pi
        if upright is None and abs(tilt) > GATE_LIMIT / 4096 * 2 * math.pi:
            upright = t
        x = integrate(x, ctl.step(sample(x, rng)), t)
    return upright if upright is not None else duration


def rk4_period(x, volts, t, substeps=10):
    h = PERIOD / substeps
    for _ in range(substeps):
        before = x[1]
        k1 = derivative(x, volts)
        k2 = derivative(x + 0.5 * h * k1, volts)
        k3 = derivative(x + 0.5 * h * k2, volts)
        k4 = derivative(x + h * k3, volts)
        x = x + h / 6.0 * (k1 + 2 * (k2 + k3) + k4)
        # The same inelastic stick capture as rip's Plant::settle.
        if x[1] != 0.0 and (abs(x[1]) <= STICK_VELOCITY or (before != 0.0 and np.sign(before) != np.sign(x[1]))):
            rest = x.copy()
            rest[1] = 0.0
            if abs(derivative(rest, volts)[1]) == 0.0:
                x[1] = 0.0
    return x


def ivp_period(x, volts, t):
    sol = solve_ivp(lambda _t, y: derivative(y, volts), (t, t + PERIOD), x, method="RK45", rtol=1e-6, atol=1e-9)
    return sol.y[:, -1]


def timed(f, repeat=1):
    best, value = math.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        value = f()
        best = min(best, time.perf_counter() - start)
    return best, value


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rip", default=str(ROOT / "target" / "release" / "rip"), help="the rip binary")
    ap.add_argument("--repeat", type=int, default=5, help="runs of rip to take the best of")
    ap.add_argument("--timing", default=str(ROOT / "target" / "release" / "examples" / "sim_timing"),
                    help="the in-process timing binary (cargo build --release -p rip-model --example sim_timing)")
    args = ap.parse_args()

    analysis = json.loads(subprocess.run([args.rip, "analyze", str(MODEL), "--json"], check=True,
                                         capture_output=True, text=True).stdout)
    a, b = linearisation()
    ra, rb = np.array(analysis["A"]), np.array(analysis["B"])[:, 0]
    gap = max(np.abs(a - ra).max() / np.abs(ra).max(), np.abs(b - rb).max() / np.abs(rb).max())
    print(f"same plant as rip: A and B agree to {gap:.1e} (relative)")
    if gap > 1e-5:
        sys.exit("the peer's parameters differ from examples/paper-rip.toml")

    steps = round(60.0 / PERIOD) * 10
    timing = [args.timing, str(MODEL), "upright_hold", "20"]
    inproc = json.loads(subprocess.run(timing, check=True, capture_output=True, text=True).stdout)
    t_inproc = inproc["best_s"]
    cmd = [args.rip, "sim", str(MODEL), "--scenario", "upright_hold", "--json"]
    t_rip, out = timed(lambda: subprocess.run(cmd, check=True, capture_output=True, text=True).stdout, args.repeat)
    rip_upright = json.loads(out)["metrics"]["upright_time_s"]
    # The same process for one control period: start-up, parsing, elaboration and JSON alone.
    short = cmd + ["--duration", "10 ms"]
    t_start, _ = timed(lambda: subprocess.run(short, check=True, capture_output=True, text=True).stdout, args.repeat)
    t_net = max(t_rip - t_start, 1e-9)
    t_rk4, up_rk4 = timed(lambda: run(rk4_period))
    t_ivp, up_ivp = timed(lambda: run(ivp_period))

    rows = [
        ("rip in-process (sim_timing)", t_inproc, inproc["upright_time_s"]),
        ("rip sim, whole process", t_rip, rip_upright),
        ("rip sim, less its start-up", t_net, rip_upright),
        ("NumPy RK4 loop (x10)", t_rk4, up_rk4),
        ("scipy solve_ivp per period", t_ivp, up_ivp),
    ]
    print(f"\n60 s of the paper's closed loop, {steps} plant steps (10 ms period, 10 RK4 substeps)")
    print(f"{'implementation':<32} {'wall time':>11} {'steps/s':>11} {'upright time':>13}")
    for name, t, up in rows:
        print(f"{name:<32} {t:>9.4f} s {steps / t:>11.3e} {up:>11.2f} s")
    fastest_python = min(t_rk4, t_ivp)
    ratio = fastest_python / t_inproc
    print(f"\nrip is {ratio:.0f}x faster than the faster Python peer (both timed in-process; target >= 100x);")
    print(f"as a whole `rip sim` process, start-up included, {fastest_python / t_rip:.0f}x "
          f"({fastest_python / t_net:.0f}x less its {t_start * 1e3:.1f} ms start-up)")
    print("(upright times differ: the paper's relay-like loop is chaotic, see examples/paper-rip.md)")
    print(json.dumps({"steps": steps, "rip_inprocess_s": t_inproc, "rip_process_s": t_rip, "rip_startup_s": t_start,
                      "numpy_rk4_s": t_rk4, "solve_ivp_s": t_ivp, "ratio": ratio,
                      "ratio_process": fastest_python / t_rip}))


if __name__ == "__main__":
    main()
