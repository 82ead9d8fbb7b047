"""Get or set a parameter of a running node through its parameter services (for machines without
ros2cli; where ros2cli exists, `ros2 param set /controller control_law passive` does the same).

    param set /controller control_law passive
    param get /controller control_law
    param list /controller

The value is parsed as YAML, like `ros2 param set` does (2 → integer, 2.0 → double, [1, 2] → array).
Exit status 0 on success, 1 when the node rejects the value (its reason is printed), 2 on usage
errors or when the node is not found.
"""
from __future__ import annotations

import argparse
import sys

import rclpy
import yaml
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from hippo_ros.common import parameter_value, use_dds_profile


def _parse(text: str):
    try:
        v = yaml.safe_load(text)
    except yaml.YAMLError:
        return text
    if isinstance(v, list) and v and all(isinstance(e, (int, float)) and not isinstance(e, bool) for e in v) \
            and any(isinstance(e, float) for e in v):
        v = [float(e) for e in v]
    return text if v is None else v


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="param", description="Get or set a parameter of a running ROS 2 node.")
    ap.add_argument("verb", choices=["get", "set", "list"])
    ap.add_argument("node", help="fully qualified node name, e.g. /controller")
    ap.add_argument("name", nargs="?")
    ap.add_argument("value", nargs="?")
    ap.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for the node's services")
    args, ros_args = ap.parse_known_args(argv)
    if args.verb in ("get", "set") and not args.name or args.verb == "set" and args.value is None:
        ap.error(f"'{args.verb}' needs a parameter name" + (" and a value" if args.verb == "set" else ""))
    use_dds_profile()
    rclpy.init(args=ros_args)
    node = rclpy.create_node("hippo_param_tool", start_parameter_services=False)
    try:
        client = AsyncParameterClient(node, args.node)
        if not client.wait_for_services(timeout_sec=args.timeout):
            print(f"param: node '{args.node}' not found (no parameter services within {args.timeout:g} s; "
                  "is ROS_DOMAIN_ID the one of the running suite?)", file=sys.stderr)
            return 2
        if args.verb == "list":
            fut = client.list_parameters()
            rclpy.spin_until_future_complete(node, fut, timeout_sec=args.timeout)
            for n in sorted(fut.result().result.names):
                print(n)
            return 0
        if args.verb == "get":
            fut = client.get_parameters([args.name])
            rclpy.spin_until_future_complete(node, fut, timeout_sec=args.timeout)
            vals = fut.result().values
            if not vals or vals[0].type == ParameterType.PARAMETER_NOT_SET:
                print(f"param: '{args.node}' has no parameter '{args.name}'", file=sys.stderr)
                return 1
            print(parameter_value(vals[0]))
            return 0
        fut = client.set_parameters([Parameter(args.name, value=_parse(args.value))])
        rclpy.spin_until_future_complete(node, fut, timeout_sec=args.timeout)
        if fut.result() is None:
            print("param: no answer from the node", file=sys.stderr)
            return 2
        res = fut.result().results[0]
        if res.successful:
            print("Set parameter successful")
            return 0
        print(f"Setting parameter failed: {res.reason}", file=sys.stderr)
        return 1
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
