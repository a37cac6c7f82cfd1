"""A ROS 2 runtime over DDS, without a ROS install (optional extra ``encircle[ros]``).

- :mod:`.messages`: ``geometry_msgs/msg/PoseStamped``, ``Twist`` and friends as
  cyclonedds IDL types with their ROS 2 type names;
- :mod:`.markers`: ``visualization_msgs/MarkerArray`` for RViz and Foxglove;
- :mod:`.robot_io`: poses in (``PoseStamped``, ``Odometry``) and commands out (``Twist``,
  ``TwistStamped``, world or body frame) in a real robot's shapes;
- :mod:`.node`: one robot's planner (subscribes to every robot's pose, publishes its own
  pose and its plan or ``cmd_vel``, stops its robot on every way out);
- :mod:`.world`: integrates the motion and publishes ground truth (a stand-in for
  motion capture);
- :mod:`.launch`: starts everything on loopback (``encircle ros run``).

Nothing is imported here; the DDS modules import ``cyclonedds``.
"""
