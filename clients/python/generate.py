"""Generates the marcopolo.v1 Python stubs from ../../proto with grpcio-tools.

Run once after `pip install -r requirements.txt`; the client also runs it when
the stubs are missing. The stubs go to ./generated (not committed).
"""
import os
import sys

from grpc_tools import protoc

HERE = os.path.dirname(os.path.abspath(__file__))
PROTO_ROOT = os.path.join(HERE, "..", "..", "proto")
OUT = os.path.join(HERE, "generated")


def generate() -> str:
    os.makedirs(OUT, exist_ok=True)
    code = protoc.main([
        "grpc_tools.protoc",
        f"-I{PROTO_ROOT}",
        f"--python_out={OUT}",
        f"--grpc_python_out={OUT}",
        os.path.join(PROTO_ROOT, "marcopolo", "v1", "marcopolo.proto"),
    ])
    if code != 0:
        raise SystemExit(f"protoc failed with exit code {code}")
    return OUT


if __name__ == "__main__":
    print(generate())
    sys.exit(0)
