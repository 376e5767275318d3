// povsky render of ${description}
// POVSKY_LAMPS switches the scene's own light sources and emission: 0 = sky layer, 1 = lamps layer.
#version 3.7;
#declare POVSKY_LAMPS = ${lamps};
#include "${scene}"
#include "${light}"
