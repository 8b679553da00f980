"""A rospy VR publisher like TELESIM's vr_publish.py (the real one needs SteamVR and a headset):
a bare geometry_msgs/Pose on RightHand/pose at 20 Hz, in SteamVR's axes (y up) relative to the
headset, and std_msgs/Bool on RightHand/trigger. The hand moves on a slow 5 cm circle, so a twin
that follows it moves. Run with the system's python3 and a ROS 1 master (ROS_MASTER_URI)."""

import math

import rospy
from geometry_msgs.msg import Pose
from std_msgs.msg import Bool

RATE_HZ = 20.0  # vr_publish.py's timer_period 0.05 s
RADIUS_M, PERIOD_S = 0.05, 4.0


def main() -> None:
    rospy.init_node("vr_publisher", disable_signals=True)
    poses = rospy.Publisher("RightHand/pose", Pose, queue_size=10)
    trigger = rospy.Publisher("RightHand/trigger", Bool, queue_size=10)
    rate = rospy.Rate(RATE_HZ)
    start = rospy.get_time()
    while not rospy.is_shutdown():
        angle = 2 * math.pi * (rospy.get_time() - start) / PERIOD_S
        pose = Pose()
        # In front of and below the headset, as a hand is.
        pose.position.x = RADIUS_M * math.cos(angle)
        pose.position.y = -0.30 + RADIUS_M * math.sin(angle)
        pose.position.z = -0.40
        pose.orientation.w = 1.0
        poses.publish(pose)
        trigger.publish(Bool(data=False))
        rate.sleep()


if __name__ == "__main__":
    main()
