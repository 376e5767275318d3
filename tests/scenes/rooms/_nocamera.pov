// povsky test scene (tests/pov/test_roomprobe.py): no camera statement (POV-Ray's camera at
// the origin) in a closed box room x -2.8..2.8, y -1.3..1.3, z -1.8..1.8.
// Named _*.pov: no sky reaches its camera, so the corpus tests leave it out.
#version 3.7;
global_settings { assumed_gamma 1 }
difference { box { <-3, -1.5, -2>, <3, 1.5, 2> } box { <-2.8, -1.3, -1.8>, <2.8, 1.3, 1.8> } pigment { rgb 1 } }
