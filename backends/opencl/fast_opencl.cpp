// placeholder: to be written
#include "core/backend_factories.h"
#include "landsight/error.h"
namespace landsight::opencl {
std::unique_ptr<FastStage> make_fast_stage() { throw Error("fast/opencl: not written yet"); }
bool device_available(std::string& detail) { detail = "not written yet"; return false; }
}
