// placeholder: to be written
#include "core/backend_factories.h"
#include "landsight/error.h"
namespace landsight::avx2 {
std::unique_ptr<FastStage> make_fast_stage() { throw Error("fast/avx2: not written yet"); }
}
