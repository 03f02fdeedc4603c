"""Topic names and frames of radarmap MCAP logs (docs/logs.md)."""

CONFIG = "/radar/config"            # radarmap.v1.SensorConfig, on start and on every revision
RUN_INFO = "/radar/run_info"        # radarmap.v1.RunInfo, once at the start
RAW = "/radar/raw"                  # radarmap.v1.RawFrame
PROFILE = "/radar/profile"          # radarmap.v1.RangeProfile
POSE = "/robot/pose"                # foxglove.PoseInFrame (frame "world"), for viewers
POSE_2D = "/robot/pose_2d"          # radarmap.v1.RobotPose, exact planar pose (read back)
POSE_ODOM = "/robot/pose_odom"      # foxglove.PoseInFrame, only when odometry differs
POSE_ODOM_2D = "/robot/pose_odom_2d"  # radarmap.v1.RobotPose with ground_truth = false
TF = "/tf"                          # foxglove.FrameTransforms: world->robot, robot->radar, robot->laser
LASER = "/laser/scan"               # foxglove.LaserScan in frame "laser"
LASER_PARAMS = "/laser/scan_params"  # radarmap.v1.LaserScanParams, whenever they change

TOPICS = (CONFIG, RUN_INFO, RAW, PROFILE, POSE, POSE_2D, POSE_ODOM, POSE_ODOM_2D, TF, LASER, LASER_PARAMS)

WORLD_FRAME = "world"
ROBOT_FRAME = "robot"
RADAR_FRAME = "radar"
LASER_FRAME = "laser"

METADATA_RUN_INFO = "radarmap.run_info"  # MCAP metadata record name
