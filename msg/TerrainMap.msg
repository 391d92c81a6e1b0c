# Simulator ground truth (evaluation only): the world's terrain label map, row-major, north-up:
# cell (row, col) covers world x = origin_x + (col + 0.5) * resolution,
# y = origin_y + (height - row - 0.5) * resolution.
Header header                 # frame_id: world
float32 resolution            # m per cell
float64 origin_x              # m, world x of the left edge
float64 origin_y              # m, world y of the bottom edge
uint32 width
uint32 height
uint8[] labels                # terrain ids, width * height
string[] names                # id -> terrain name
