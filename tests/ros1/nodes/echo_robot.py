"""A rospy robot that echoes its commands as joint states: what a forward_position_controller
and a joint_state_broadcaster do, minus the arm. It takes std_msgs/Float64MultiArray on
/forward_position_controller/commands and publishes sensor_msgs/JointState on /joint_states at
100 Hz with the newest commanded positions (the joints given on the command line at first).
Run with the system's python3 and a ROS 1 master: echo_robot.py NAMES_CSV POSITIONS_CSV"""

import sys
import threading

import rospy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray


def main() -> None:
    names = sys.argv[1].split(",")
    positions = [float(p) for p in sys.argv[2].split(",")]
    lock = threading.Lock()

    def on_command(msg: Float64MultiArray) -> None:
        if len(msg.data) == len(names):
            with lock:
                positions[:] = list(msg.data)

    rospy.init_node("echo_robot", disable_signals=True)
    rospy.Subscriber("/forward_position_controller/commands", Float64MultiArray, on_command)
    states = rospy.Publisher("/joint_states", JointState, queue_size=10)
    rate = rospy.Rate(100.0)
    while not rospy.is_shutdown():
        with lock:
            now = list(positions)
        msg = JointState(name=names, position=now)
        msg.header.stamp = rospy.Time.now()
        states.publish(msg)
        rate.sleep()


if __name__ == "__main__":
    main()
