# A bird's-eye view of the ground (sterling/BevNodelet): the warped camera image, what the camera saw,
# and the BEV's geometry. Pixel convention: column = (half_width - y) * resolution,
# row = (x_max - x) * resolution for a ground point (x, y) in header.frame_id (base_link).
Header header                # frame_id: the base frame; stamp: the camera image's
sensor_msgs/Image image      # the BEV in the camera's encoding (bgr8, rgb8 or mono8)
sensor_msgs/Image valid      # mono8: 255 where the camera saw the ground, 0 elsewhere
float64 resolution           # px/m
float64 x_min                # m
float64 x_max                # m
float64 half_width           # m
