image: hospital_lobby.pgm
resolution: 0.05
origin:
- -0.1
- -0.1
- 0.0
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
name: hospital_lobby
description: 'hospital lobby: 12 m x 8 m, entrance A in the bottom wall, a reception
  desk, the ward corridor mouth at x = 9.6 m, 8 square obstacles of 1.22 m'
entrance:
- 2.5
- 4.1
desk:
- 0.0
- 1.6
- 0.6
- 2.0
ward_x: 9.6
corridor:
- 5.9
- 1.4
obstacles:
- - 4.4
  - 1.6
- - 6.8
  - 1.0
- - 8.0
  - 3.0
- - 3.0
  - 3.6
- - 5.6
  - 3.4
- - 6.8
  - 5.4
- - 1.6
  - 6.0
- - 4.2
  - 5.8
obstacle_size: 1.22
