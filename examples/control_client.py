#!/usr/bin/env python3
"""Drive `wair-cli control` from Python (standard library only): the protocol in 100 lines.

A toy plant: Husky standing still on level ground, its sensors read without noise. The client
says hello, sends the start-up hold (frames at t < 0, robot still) and one second of frames from
t = 0, applies nothing (a real client would hand `tau` and `thrust_body` to its simulator and step
it), and checks what comes back. It also sends one bad line to show the error reply.

    cargo build --release -p wair-cli
    python3 examples/control_client.py --wair target/release/wair-cli
"""
import argparse
import json
import math
import subprocess
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wair", default="wair-cli", help="path of the wair-cli executable")
    ap.add_argument("--seconds", type=float, default=1.0, help="sensor time to run after the release (s)")
    args = ap.parse_args()

    ctl = subprocess.Popen([args.wair, "control"], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                           text=True, bufsize=1)

    def send(obj_or_text):
        """One line out, one line back (the controller answers every line, in order)."""
        line = obj_or_text if isinstance(obj_or_text, str) else json.dumps(obj_or_text)
        ctl.stdin.write(line + "\n")
        ctl.stdin.flush()
        reply = ctl.stdout.readline()
        if not reply:
            sys.exit("wair-cli control closed its output")
        return json.loads(reply)

    hello = send({"hello": {"protocol": 1, "client": "examples/control_client.py"}})
    if "hello" not in hello:
        sys.exit(f"hello refused: {hello}")
    h = hello["hello"]
    dt, hold, q0 = h["dt"], h["startup_hold_s"], h["initial_q"]
    print(f"controller: wair {h['wair_version']}, {h['mode']}, dt {dt} s, MPC {h['mpc_rate_hz']} Hz, "
          f"robot {h['robot']['name']} {h['robot']['mass_kg']} kg")
    print("joints:", " ".join(h["joint_order"]))

    def frame(t):
        # standing still and level: no rotation, the accelerometer reads +g along body z
        return {"t": t, "imu": {"gyro": [0.0, 0.0, 0.0], "accel": [0.0, 0.0, h["robot"]["gravity_mps2"]]},
                "joints": {"q": q0}}

    n_hold = round(hold / dt)
    for k in range(n_hold, 0, -1):
        r = send(frame(-k * dt))
        assert r["status"] == "calibrating", r
    print(f"start-up hold: {n_hold} frames, status calibrating, "
          f"hold torques up to {max(abs(x) for x in r['tau']):.3f} N m")

    steps = round(args.seconds / dt)
    peak_tau, peak_thrust, last = 0.0, 0.0, None
    for k in range(steps):
        t = k * dt
        if k == steps // 2:
            # a bad line: NaN in the gyro; the previous command comes back, with the field named
            bad = json.dumps(frame(t)).replace("[0.0, 0.0, 0.0]", "[0.0, NaN, 0.0]", 1)
            r = send(bad)
            assert r["status"] == "error" and r["error"]["field"] == "imu.gyro[1]", r
            assert r["tau"] == last["tau"], "the previous command is held"
            print(f"t = {t:.3f} s: bad line -> {r['error']['field']}: {r['error']['message']} "
                  f"(held {r['held']})")
            continue
        r = send(frame(t))
        assert r["status"] == "ok", r
        assert len(r["tau"]) == 12 and all(math.isfinite(x) for x in r["tau"]), r
        peak_tau = max(peak_tau, max(abs(x) for x in r["tau"]))
        peak_thrust = max(peak_thrust, math.sqrt(sum(x * x for x in r["thrust_body"])))
        last = r
    assert peak_tau <= h["robot"]["torque_max_nm"] + 1e-9
    print(f"released at t = 0: {steps - 1} commands, peak |tau| {peak_tau:.2f} N m, "
          f"peak thrust {peak_thrust:.1f} N")

    ctl.stdin.close()  # EOF: the controller finishes its log and exits 0
    code = ctl.wait()
    print(f"wair-cli control exited with {code}")
    return code


if __name__ == "__main__":
    sys.exit(main())
