// povsky test scene (tests/pov/test_roomprobe.py): the camera inside a solid box (no room).
// Named _*.pov: no sky reaches its camera, so the corpus tests leave it out.
#version 3.7;
global_settings { assumed_gamma 1 }
camera { location <0, 1, 0> look_at <0, 1, 1> }
box { <-5, -1, -5>, <5, 3, 5> pigment { rgb 1 } }
