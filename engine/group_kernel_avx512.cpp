// The AVX-512 path: eight groups in one 512-bit register, each member's A_i formed in its lane. Compiled with
// -mavx512f -mavx512dq -mavx512vl -ffp-contract=off (CMakeLists.txt: AVX-512 F implies FMA,
// which must not contract); run only where CPUID reports all three.
#define OPH_KERNEL_NS avx512_path
#include "engine/group_kernel_impl.hpp"

namespace oph::kernels {
#if defined(__AVX512F__)
constinit const GroupKernel avx512_kernel = avx512_path::make_kernel<avx512_path::Pack<avx512_path::D8, 1>>();
#else
constinit const GroupKernel avx512_kernel = {};
#endif
}  // namespace oph::kernels
