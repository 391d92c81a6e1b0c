# Tactile state of a legged robot's feet (Spot-like), one entry per foot in `names` order.
# Ground penetration follows the published STERLING extraction: -1 when the foot is not in contact.
Header header                      # frame_id: the body frame the positions are given in (base_link)
string[] names                     # e.g. [front_left, front_right, rear_left, rear_right]
bool[] contact                     # true while the foot is in stance
geometry_msgs/Point[] position     # m, foot position relative to the body frame
float32[] penetration_mean         # m, estimated ground penetration depth (mean over the stance), -1 if no contact
float32[] penetration_std          # m, its standard deviation, -1 if no contact
