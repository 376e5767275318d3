// The sky's radiance is ${scale} * povsky_sky(direction); povsky_sky is computed in double
// precision, divided by ${scale} into [0,1] and clamped there (POV-Ray wraps function values
// modulo 1), and the color_map restores the magnitude.  Below the horizon it is the ground
// glow's radiance (0 without a ground term).
#declare povsky_up = function(x, y, z) { (x*(${up_x}) + y*(${up_y}) + z*(${up_z})) / sqrt(x*x + y*y + z*z) }
#declare povsky_dot = function(x, y, z, sx, sy, sz) { (x*sx + y*sy + z*sz) / sqrt(x*x + y*y + z*z) }
#declare povsky_sky = function(x, y, z) {
  select(povsky_up(x, y, z), ${below}, 0,
${terms}
  )
}
sky_sphere {
  pigment {
    function { min(max(povsky_sky(x, y, z) / ${scale}, 0), 1) }
    color_map { [0 rgb 0] [1 rgb ${top}] }
  }
  emission rgb 1
}
