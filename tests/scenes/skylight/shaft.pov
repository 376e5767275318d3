// A room lit only through a deep skylight shaft: the sun reaches the floor the camera sees
// only when it is high (around noon in June); the camera sees no sky. For the sun pilot.
#version 3.7;
global_settings { assumed_gamma 1.0 }
camera { location <0, 1.6, -3.5> look_at <0, 0, 0.5> right x*4/3 up y angle 60 }
#declare Wall = texture { pigment { rgb 0.7 } finish { diffuse 0.8 } }
// room 8 x 3 x 8 (x, y, z), ceiling at 3 with a 1.6 x 1.6 hole at the centre
difference {
  box { <-4.2, -0.2, -4.2>, <4.2, 3.2, 4.2> }
  box { <-4, 0, -4>, <4, 3, 4> }
  box { <-0.8, 2.9, -0.8>, <0.8, 3.3, 0.8> }
  texture { Wall }
}
// the shaft: 1.6 x 1.6, 1.5 high above the ceiling
difference {
  box { <-1.0, 3.2, -1.0>, <1.0, 4.7, 1.0> }
  box { <-0.8, 3.1, -0.8>, <0.8, 4.8, 0.8> }
  texture { Wall }
}
plane { y, -0.2 texture { Wall } }
