// placeholder: to be written
#include "core/backend_factories.h"
#include "landsight/error.h"
namespace landsight::sse41 {
std::unique_ptr<FastStage> make_fast_stage() { throw Error("fast/sse41: not written yet"); }
}
