#include "engine/group_kernel.hpp"

#include "engine/simd_path.hpp"

namespace oph {

const GroupKernel& group_kernel(SimdPath path) {
    switch (path) {
        case SimdPath::Scalar: return kernels::scalar_kernel;
        case SimdPath::Sse2: return kernels::sse2_kernel;
        case SimdPath::Avx2: return kernels::avx2_kernel;
        case SimdPath::Avx512: return kernels::avx512_kernel;
    }
    return kernels::scalar_kernel;
}

}  // namespace oph
