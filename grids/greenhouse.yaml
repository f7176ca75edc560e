image: greenhouse.pgm
resolution: 0.05
origin:
- -0.1
- -0.1
- 0.0
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
name: greenhouse
description: 'greenhouse: 4 plant rows of 5 m x 0.5 m, 0.8 m aisles (dead ends at
  the far wall), a 1.5 m headland corridor, walls all round'
aisles:
- - 0.0
  - 0.8
- - 1.3
  - 2.1
- - 2.6
  - 3.4
- - 3.9
  - 4.7
- - 5.2
  - 6.0
rows_x:
- 1.5
- 6.5
