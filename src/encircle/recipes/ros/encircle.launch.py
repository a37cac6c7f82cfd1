"""ROS 2 launch file: encircle's planner nodes for a fleet of differential-drive robots.

    encircle recipes copy ros/encircle.launch .     # or use `encircle recipes path ros/encircle.launch`
    ros2 launch encircle.launch.py scenario:=arena.yaml \\
        names:=tb3_0,tb3_1,tb3_2,tb3_3,target robots:=tb3_1

starts ``encircle ros node`` (encircle with its ``ros`` extra on the machine) for each
robot of ``robots`` (default: every robot of ``names``, all on this machine), in wall
clock, commanding ``geometry_msgs/TwistStamped`` in the body frame on ``cmd_topic``.

The defaults take what a stock TurtleBot publishes: ``nav_msgs/Odometry`` on
``/{robot}/odom`` in frame ``odom`` (``odom_frame``), each robot's odom frame placed in
the world frame by ``odom_origin``: ``start`` (default) puts it at the robot's scenario
start position facing the world's +x, so start each base there, facing +x; or give the
measured origins, ``odom_origin:='tb3_0=0.5,1.0,0.0;tb3_1=...'`` (x [m], y [m], yaw
[rad] per robot, ``;`` between robots). With motion capture in the world frame instead:
``pose_topic:='/vrpn/{robot}/pose' pose_type:=pose odom_origin:=none``. The DDS domain is
``ROS_DOMAIN_ID``, as for every ROS 2 process.

Not run here (no ROS install on the development machines); the tests only check that
it parses. Each node is a plain process (``ExecuteProcess``), so nothing but the
``launch`` package is needed.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, OpaqueFunction
from launch.substitutions import LaunchConfiguration

ARGUMENTS = {
    "scenario": ("arena.yaml", "the scenario file (arena, obstacles, robots)"),
    "names": ("tb3_0,tb3_1,tb3_2,tb3_3,target", "ROS names of the robots: pursuers in file order, then the evaders"),
    "robots": ("", "the robots whose nodes run on this machine (default: all of names)"),
    "pose_topic": ("/{robot}/odom", "every robot's pose topic ({robot} is its name)"),
    "pose_type": ("odometry", "pose (geometry_msgs/PoseStamped) or odometry (nav_msgs/Odometry)"),
    "odom_frame": ("odom", "frame_id of a robot's odometry ({robot} is its name)"),
    "odom_origin": ("start", "each odom frame's pose in the world frame: start, none, or ROBOT=X,Y,YAW;..."),
    "cmd_topic": ("/{robot}/cmd_vel", "the command topic"),
    "cmd_type": ("twist-stamped", "twist or twist-stamped"),
    "world_frame": ("world", "the frame every robot plans in"),
    "seed": ("0", "seeds the strategies as in `encircle run`"),
}


def _nodes(context):
    value = {name: LaunchConfiguration(name).perform(context) for name in ARGUMENTS}
    names = [n.strip() for n in value["names"].split(",") if n.strip()]
    robots = [r.strip() for r in value["robots"].split(",") if r.strip()] or names
    origins = [o.strip() for o in value["odom_origin"].split(";") if o.strip() and o.strip() != "none"]
    processes = []
    for robot in robots:
        cmd = ["encircle", "ros", "node", value["scenario"], "--robot", robot, "--names", ",".join(names)]
        cmd += ["--clock", "wall", "--seed", value["seed"], "--world-frame", value["world_frame"]]
        cmd += ["--localisation", value["pose_topic"], "--localisation-type", value["pose_type"]]
        cmd += ["--pose-topic", value["pose_topic"], "--pose-type", value["pose_type"]]
        cmd += ["--odom-frame", value["odom_frame"], *(a for o in origins for a in ("--odom-origin", o))]
        cmd += ["--cmd-topic", value["cmd_topic"], "--cmd-type", value["cmd_type"], "--cmd-frame", "body"]
        processes.append(ExecuteProcess(cmd=cmd, name=f"encircle_{robot}", output="screen", sigterm_timeout="5"))
    return processes


def generate_launch_description():
    declared = [DeclareLaunchArgument(name, default_value=d, description=h) for name, (d, h) in ARGUMENTS.items()]
    return LaunchDescription([*declared, OpaqueFunction(function=_nodes)])
