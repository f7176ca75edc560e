image: lab.pgm
resolution: 0.05
origin: [-0.2, -0.2, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
name: lab
description: A hand-drawn office lab (10 m x 7 m, 0.05 m cells) in ROS map_server format, with unknown space outside the walls.
start: [120, 12]
goal: [14, 186]
