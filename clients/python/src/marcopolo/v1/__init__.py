"""The marcopolo.v1 protobuf and gRPC stubs.

`marcopolo_pb2` and `marcopolo_pb2_grpc` are generated here from
proto/marcopolo/v1/marcopolo.proto when the package is built (setup.py);
they are not in the source tree. Use them for what the `marcopolo` API does
not wrap; the proto's comments are their documentation.
"""
