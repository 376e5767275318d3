// An old-style sky: a huge glowing hollow sphere around the scene.
#version 3.7;
global_settings { assumed_gamma 1 }
camera { location <0, 1, -4> look_at <0, 0.5, 0> }
light_source { <2, 4, -3> color rgb 1 }
sphere { 0, 1 hollow pigment { rgb <0.4, 0.6, 1> } finish { emission 1 diffuse 0 } scale 5000 }
sphere { <0, 0.5, 0>, 0.5 pigment { rgb 0.7 } }
plane { y, 0 pigment { rgb 0.6 } }
