// No #version at all: POV-Ray 3.7 treats this as a 3.62 scene.
global_settings { assumed_gamma 1 }
camera { location <0, 1, -4> look_at <0, 0.5, 0> }
sphere { <0, 0.5, 0>, 0.5 pigment { rgb 0.7 } finish { ambient 0.4 } }
plane { y, 0 pigment { rgb 0.6 } }
