// povsky render of ${description}
// the ${layer} layer's copy of the scene (povsky.pov.rewrite.LAYERS)
#version 3.7;
#include "${scene}"
#include "${light}"
${camera}
