// povsky analytic cases (tests/test_daylight_analytic.py): three closed black boxes, each with
// a centred square roof opening a x a whose top is h = 1 above the inner floor (y = 0), the roof
// 1 mm thick, the box a + 2 wide; a/h = 0.5 (x = 0), 1 (x = 10) and 2 (x = 20).  Black
// (pigment 0, diffuse 1): nothing is reflected, so a sensor on a floor's centre sees only the
// sky through its opening.  Nothing else: no ground (the open sensors stand at x = -1000).
#version 3.7;
global_settings { assumed_gamma 1 }
camera { location <10, 5, -20> look_at <10, 0, 0> }

#declare Black = texture { pigment { rgb 0 } finish { ambient 0 emission 0 diffuse 1 } }

#macro RoofBox(X, A)
  #local W = A / 2 + 1;
  difference {
    box { <-W - 0.1, -0.1, -W - 0.1>, <W + 0.1, 1, W + 0.1> }
    box { <-W, 0, -W>, <W, 0.999, W> }
    box { <-A / 2, 0.5, -A / 2>, <A / 2, 1.5, A / 2> }
    texture { Black }
    translate <X, 0, 0>
  }
#end

RoofBox(0, 0.5)
RoofBox(10, 1)
RoofBox(20, 2)
