# iaso_msgs/msg/Keypoints2D: the 33 MediaPipe Pose landmarks of one camera frame.
# Published by `iaso node camera` on <prefix>/keypoints2d; read by `iaso node fuser`.
uint8 TIME_MEDIA=0
uint8 TIME_WALL=1
uint8 FRAME=0
uint8 END_OF_STREAM=1
# stamp: wall-clock (unix) time the frame was grabbed; frame_id: the camera's name
std_msgs/Header header
# frame number within the source (gaps mean the camera dropped frames)
uint32 frame_index
# the time line cameras are paired on: media time of a video file (TIME_MEDIA) or
# the capture stamp in unix seconds (TIME_WALL, live devices)
float64 time_s
uint8 time_base
# nominal frame rate of the source
float64 fps
# size in pixels of the image the keypoints were measured in
uint32 width
uint32 height
# FRAME, or END_OF_STREAM when the source ended (no keypoints then)
uint8 status
# 33 x (x px, y px, visibility), landmark-major, NaN when no person was found
float64[] keypoints
# 33 x (x, y, z) metres: MediaPipe world landmarks (origin between the hips, y down)
float64[] world
