"""A small marcopolo.v1 client: loads a WorldSnapshot written by
`marcopolo snapshot SCENARIO --out FILE.binpb`, calls ComputeFields and
PlanPath, and prints P_S^k and the path.

    python3 marcopolo_client.py --addr 127.0.0.1:50051 --snapshot world.binpb --sensor 0 --to 180,140
"""
import argparse
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def stubs():
    generated = os.path.join(HERE, "generated")
    if not os.path.exists(os.path.join(generated, "marcopolo", "v1", "marcopolo_pb2_grpc.py")):
        sys.path.insert(0, HERE)
        import generate

        generate.generate()
    sys.path.insert(0, generated)
    from marcopolo.v1 import marcopolo_pb2, marcopolo_pb2_grpc

    return marcopolo_pb2, marcopolo_pb2_grpc


def main(argv=None) -> int:
    import grpc

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--addr", default="127.0.0.1:50051")
    parser.add_argument("--snapshot", required=True, help="binary marcopolo.v1.WorldSnapshot")
    parser.add_argument("--sensor", type=int, default=0)
    parser.add_argument("--to", required=True, help="goal X,Y")
    args = parser.parse_args(argv)
    pb, rpc = stubs()
    snapshot = pb.WorldSnapshot()
    with open(args.snapshot, "rb") as f:
        snapshot.ParseFromString(f.read())
    x, y = (float(v) for v in args.to.split(","))
    limit = 512 * 1024 * 1024
    options = [("grpc.max_receive_message_length", limit), ("grpc.max_send_message_length", limit)]
    with grpc.insecure_channel(args.addr, options=options) as channel:
        stub = rpc.FieldServiceStub(channel)
        fields = stub.ComputeFields(pb.ComputeFieldsRequest(snapshot=snapshot, gain=True), timeout=60)
        print(f"P_S^k = {fields.p_track_k:.6f} area_coverage = {fields.area_coverage:.6f} "
              f"grid {fields.nx}x{fields.ny} gain shape {list(fields.gain.shape)} backend {fields.backend}")
        path = stub.PlanPath(pb.PlanPathRequest(snapshot=snapshot, sensor=args.sensor, goal=pb.Point(x=x, y=y)), timeout=60)
        if not path.found:
            print(f"no path ({path.expansions} expansions)")
            return 1
        points = " ".join(f"({p.x:.1f},{p.y:.1f})" for p in path.path)
        print(f"path of {len(path.path)} cells, length {path.length:.2f}, cost {path.cost:.3f}, "
              f"reward {path.reward:.3f}, {path.expansions} expansions")
        print(points)
    return 0


if __name__ == "__main__":
    sys.exit(main())
