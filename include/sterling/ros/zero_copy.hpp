// A process-wide record of the last messages the nodelets published, so that a probe in the same
// manager can tell whether what it received is the published object itself (no serialization).
#pragma once

namespace sterling {
namespace ros_glue {

/// Remembers the address of a message just published (the last 64 are kept).
void rememberPublished(const void* message);
/// True when `message` is one of the remembered objects.
bool wasPublished(const void* message);

}  // namespace ros_glue
}  // namespace sterling
