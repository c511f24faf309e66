// MCAP's protobuf profile: a Schema's data is a serialized google.protobuf.FileDescriptorSet
// holding the message's .proto file and every file it depends on (dependencies first).
#pragma once

#include <google/protobuf/descriptor.h>

#include "sintonia/recorder/mcap_format.h"

namespace sintonia::recorder {

/// The serialized FileDescriptorSet for `descriptor` (its file and all transitive dependencies,
/// each once, dependencies before dependants).
mcap::Bytes file_descriptor_set(const google::protobuf::Descriptor* descriptor);

}  // namespace sintonia::recorder
