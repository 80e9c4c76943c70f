// A layering probe (CMakeLists.txt, oph_layering_probe): includes one header through one
// module's include path. It compiles only when that module may see the header.
#include OPH_PROBE_HEADER

int oph_layering_probe_symbol = 0;
