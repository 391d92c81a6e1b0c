# Simulator ground truth (evaluation only, never used for training): the terrain under the robot.
Header header
uint8 id          # index into the terrain library (see TerrainMap.names)
string name       # terrain name, e.g. cement_sidewalk
string overlay    # visual overlay on top of it ("" or "leaves"); the feel is the terrain's own
