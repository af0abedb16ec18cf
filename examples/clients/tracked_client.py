#!/usr/bin/python3
"""A team's AI reading vigil (or any tracker) the way it reads the league's
tracker: join the tracked-frame multicast group, parse each datagram as a
TrackerWrapperPacket (proto/ssl_tracked.proto), use the frame.

Needs Debian's python3-protobuf and protoc (protobuf-compiler); the Python
module for the .proto is generated into a temporary folder at start-up.

    examples/clients/tracked_client.py [GROUP:PORT] [--iface IPV4] [--count N] [--source NAME]

Prints one line per frame, as examples/clients/tracked_client.cc does.
"""
import argparse
import importlib
import pathlib
import socket
import struct
import subprocess
import sys
import tempfile


def tracked_module():
    proto_dir = pathlib.Path(__file__).resolve().parents[2] / "proto"
    out = tempfile.mkdtemp(prefix="vigil_client_")
    subprocess.run(["protoc", f"-I{proto_dir}", f"--python_out={out}", str(proto_dir / "ssl_tracked.proto")],
                   check=True)
    sys.path.insert(0, out)
    return importlib.import_module("ssl_tracked_pb2")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("endpoint", nargs="?", default="224.5.23.2:10010", help="GROUP:PORT")
    p.add_argument("--iface", default="0.0.0.0", help="IPv4 address of the interface to join on (127.0.0.1: lo)")
    p.add_argument("--count", type=int, default=-1, help="frames to print (default: until stopped)")
    p.add_argument("--source", default="", help="only frames of this source_name")
    a = p.parse_args()
    group, port = a.endpoint.rsplit(":", 1)
    tracked = tracked_module()

    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    # Other trackers and the autoreferees listen on the same group and port.
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
    sock.bind(("", int(port)))
    sock.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP,
                    struct.pack("4s4s", socket.inet_aton(group), socket.inet_aton(a.iface)))

    packet = tracked.TrackerWrapperPacket()
    printed = 0
    while a.count < 0 or printed < a.count:
        data = sock.recv(65536)
        try:
            packet.ParseFromString(data)
        except Exception:  # not a TrackerWrapperPacket
            continue
        if not packet.HasField("tracked_frame"):
            continue
        # source_name and uuid tell trackers on one group apart.
        if a.source and packet.source_name != a.source:
            continue
        f = packet.tracked_frame
        yellow = sum(1 for r in f.robots if r.robot_id.team == tracked.YELLOW)
        line = f"frame {f.frame_number} t={f.timestamp:.4f} source={packet.source_name}"
        if f.balls:
            b = f.balls[0]
            line += f" ball={b.pos.x:.3f},{b.pos.y:.3f},{b.pos.z:.3f}"
            if b.HasField("vel"):
                line += f" vel={b.vel.x:.2f},{b.vel.y:.2f},{b.vel.z:.2f}"
        else:
            line += " ball=none"
        line += f" robots={yellow} yellow,{len(f.robots) - yellow} blue"
        print(line, flush=True)
        printed += 1


if __name__ == "__main__":
    main()
