// The AVX2 path: four groups in one 256-bit register, members gathered. Compiled with
// -mavx2 -ffp-contract=off (CMakeLists.txt); run only where CPUID reports AVX2.
#define OPH_KERNEL_NS avx2_path
#include "engine/group_kernel_impl.hpp"

namespace oph::kernels {
#if defined(__AVX2__)
constinit const GroupKernel avx2_kernel = avx2_path::make_kernel<avx2_path::Pack<avx2_path::D4, 1>>();
#else
constinit const GroupKernel avx2_kernel = {};
#endif
}  // namespace oph::kernels
