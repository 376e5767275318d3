// A groundless scene (the external-scene class "an object on a black background"): a small
// gold-ish spire (a cone on a sphere) with no ground plane under it, seen from above so that
// most of the frame (~75 %) is the black below the horizon.  povsky's automatic exposure must
// expose the lit spire, not the black (tests/compose/test_exposure_round4.py).
#version 3.7;

global_settings { assumed_gamma 1.0 }

#default { finish { ambient 0 diffuse 0.8 } }

background { rgb 0 }

camera {
  perspective
  location <0, 1.75, -1.55>
  look_at  <0, 0.95, 0>
  right    x*4/3
}

union {
  sphere { <0, 0.5, 0>, 0.5 }
  cone { <0, 0.8, 0>, 0.38, <0, 2.0, 0>, 0.0 }
  pigment { rgb <0.9, 0.7, 0.25> }
}
