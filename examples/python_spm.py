"""A sensory processing module in Python for `ses serve` (PyPI: eclipse-zenoh, the same
version as the service's zenoh crate, 1.10.2).

It declares its liveliness token, defines a task and makes it current, posts a few
events from two places, prints every change of the focus of attention the service
publishes, and asks the service what it holds near the first place.

    ses serve --clock events --name demo &
    python examples/python_spm.py --connect tcp/127.0.0.1:7447 --name demo
"""

import argparse
import json
import time

import zenoh


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--connect", default="tcp/127.0.0.1:7447", help="the service's endpoint")
    parser.add_argument("--name", default="ses", help="the robot's name in the key space")
    parser.add_argument("--events", type=int, default=20, help="events to post")
    args = parser.parse_args()

    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps("client"))
    conf.insert_json5("connect/endpoints", json.dumps([args.connect]))
    # Multicast scouting sends to a multicast group: off, the service is named above.
    conf.insert_json5("scouting/multicast/enabled", "false")
    prefix = f"ses/{args.name}"
    focus_changes = []
    with zenoh.open(conf) as session:
        token = session.liveliness().declare_token(f"{prefix}/spm/python_camera")

        def on_focus(sample: zenoh.Sample) -> None:
            line = json.loads(sample.payload.to_string())
            focus_changes.append(line)
            print(f"focus at t={line['t']:.2f} s: node {line['node']} salience {line['salience']:.3f}", flush=True)

        subscriber = session.declare_subscriber(f"{prefix}/out/foa", on_focus)
        time.sleep(0.3)  # let the subscription reach the service
        session.put(f"{prefix}/task/look_at_faces", json.dumps({"words": ["face"], "value": 2.0, "t": 0.0}))
        for i in range(args.events):
            t = 0.5 + 0.25 * i
            # A face at 30 deg most of the time, a sound at -60 deg now and then.
            if i % 4 == 3:
                event = {"t": t, "sensor": "sound", "az": -60.0, "latency": 0.2}
                key = f"{prefix}/event/python_microphones"
            else:
                event = {"t": t, "sensor": "visual", "az": 30.0, "el": 5.0, "tags": ["face"], "latency": 0.1}
                key = f"{prefix}/event/python_camera"
            # BLOCK: Zenoh's default congestion control drops a put when the link is busy.
            session.put(key, json.dumps(event), congestion_control=zenoh.CongestionControl.BLOCK)
        session.put(f"{prefix}/clock", json.dumps({"t": 0.5 + 0.25 * args.events + 1.0}))
        time.sleep(0.5)
        near = []
        for reply in session.get(f"{prefix}/query?az=30;el=5;rings=1", timeout=5.0):
            if reply.ok is not None:
                near = json.loads(reply.ok.payload.to_string())
        print(f"events near 30 deg: {len(near)}", flush=True)
        print(f"focus changes seen: {len(focus_changes)}", flush=True)
        subscriber.undeclare()
        token.undeclare()


if __name__ == "__main__":
    main()
