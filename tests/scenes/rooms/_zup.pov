// povsky test scene (tests/pov/test_roomprobe.py): a box room with z up, metres.
// Named _*.pov: a room-probe fixture the corpus tests leave out (test_rewrite's sky check
// needs a mean > 0.02 at recursion_limit 1; these rooms' small windows give 0.005-0.008).
// Room x 0..4 by y 0..3, floor z = 0, ceiling z = 2.6, an open window in the y = 0 wall
// (x 1..3, z 0.9..2.1); a computed, rotated camera (POV-Ray evaluates its location).
#version 3.7;
global_settings { assumed_gamma 1 }
#declare Eye = <1, 1, 1.5>;
camera { location <0, 0, 0> sky z up z right -x*4/3 look_at <0, 1, 0> translate Eye }
difference {
  box { <-0.2, -0.2, -0.2>, <4.2, 3.2, 2.8> }
  box { <0, 0, 0>, <4, 3, 2.6> }
  box { <1, -0.3, 0.9>, <3, 0.1, 2.1> }
  pigment { rgb 0.6 }
}
plane { z, -0.3 pigment { rgb 0.3 } }
