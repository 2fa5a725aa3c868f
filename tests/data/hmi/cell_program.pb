€”“ŽçŸçËpick_and_placeAG90
G0 X0 Y0 Z1000
M100 P0 ; magnet 0 on
G1 X500 Y200 Z1000 F200
 *pick_and_place*square