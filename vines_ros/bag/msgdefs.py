"""The message definitions and type hashes of the vines topics' types, as rosbags' Jazzy
type store gives them (``generate_msgdef``, ``hash_rihs01``): the bag writer registers its
schemas from this table instead of building the whole type store (about 0.2 s at the start
of every recording). tests/test_msgdefs.py checks the table against rosbags; after a rosbags
upgrade changes them, regenerate it with ``python scripts/write_msgdefs.py``."""

from __future__ import annotations

DEFINITIONS: dict[str, tuple[str, str]] = {
    "diagnostic_msgs/msg/DiagnosticArray": (
        (
            "std_msgs/Header header\n"
            "diagnostic_msgs/DiagnosticStatus[] status\n"
            "================================================================================\n"
            "MSG: std_msgs/Header\n"
            "builtin_interfaces/Time stamp\n"
            "string frame_id\n"
            "================================================================================\n"
            "MSG: builtin_interfaces/Time\n"
            "int32 sec\n"
            "uint32 nanosec\n"
            "================================================================================\n"
            "MSG: diagnostic_msgs/DiagnosticStatus\n"
            "byte OK=0\n"
            "byte WARN=1\n"
            "byte ERROR=2\n"
            "byte STALE=3\n"
            "byte level\n"
            "string name\n"
            "string message\n"
            "string hardware_id\n"
            "diagnostic_msgs/KeyValue[] values\n"
            "================================================================================\n"
            "MSG: diagnostic_msgs/KeyValue\n"
            "string key\n"
            "string value\n"
        ),
        "RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e",
    ),
    "rosgraph_msgs/msg/Clock": (
        (
            "builtin_interfaces/Time clock\n"
            "================================================================================\n"
            "MSG: builtin_interfaces/Time\n"
            "int32 sec\n"
            "uint32 nanosec\n"
        ),
        "RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564",
    ),
    "sensor_msgs/msg/JointState": (
        (
            "std_msgs/Header header\n"
            "string[] name\n"
            "float64[] position\n"
            "float64[] velocity\n"
            "float64[] effort\n"
            "================================================================================\n"
            "MSG: std_msgs/Header\n"
            "builtin_interfaces/Time stamp\n"
            "string frame_id\n"
            "================================================================================\n"
            "MSG: builtin_interfaces/Time\n"
            "int32 sec\n"
            "uint32 nanosec\n"
        ),
        "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e",
    ),
    "std_msgs/msg/Float64MultiArray": (
        (
            "std_msgs/MultiArrayLayout layout\n"
            "float64[] data\n"
            "================================================================================\n"
            "MSG: std_msgs/MultiArrayLayout\n"
            "std_msgs/MultiArrayDimension[] dim\n"
            "uint32 data_offset\n"
            "================================================================================\n"
            "MSG: std_msgs/MultiArrayDimension\n"
            "string label\n"
            "uint32 size\n"
            "uint32 stride\n"
        ),
        "RIHS01_1025ddc6b9552d191f89ef1a8d2f60f3d373e28b283d8891ddcc974e8c55397f",
    ),
    "std_msgs/msg/String": (
        ("string data\n"),
        "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18",
    ),
}
"""Type name -> (ros2msg text with its dependencies, RIHS01 hash)."""
