# One verified loop closure of dsc ros2 (topic <prefix>/loop_closure, default /dsc/loop_closure).
# The same loop also goes out as geometry_msgs/msg/PoseWithCovarianceStamped on
# <prefix>/loop_pose for back ends that use standard messages only.

# stamp: the query scan's header.stamp; frame_id: the LiDAR frame of the clouds.
std_msgs/Header header
# The match scan's header.stamp (the older frame of the loop).
builtin_interfaces/Time match_stamp
# Frame numbers in dsc ros2's map: 0, 1, ... in order of arrival (after a loaded map's last).
int64 query_frame
int64 match_frame
# The query scan's pose in the match scan's LiDAR frame (T_match_query).
geometry_msgs/Pose pose
# 6x6 row-major, order x y z rotation-x rotation-y rotation-z (as ROS's covariances): the
# registration's information, and its inverse.
float64[36] information
float64[36] covariance
# Descriptor distance of the candidate; the descriptor's yaw estimate in radians (NaN: none);
# the registration's fitness (share of points matched) and inlier RMSE in metres.
float64 distance
float64 yaw
float64 fitness
float64 rmse
