#include "sintonia/recorder/protobuf_schema.h"

#include <google/protobuf/descriptor.pb.h>

#include <set>
#include <string>

namespace sintonia::recorder {
namespace {

void add_file(const google::protobuf::FileDescriptor* f, std::set<std::string>& seen,
              google::protobuf::FileDescriptorSet& set) {
  if (!seen.insert(f->name()).second) return;
  for (int i = 0; i < f->dependency_count(); ++i) add_file(f->dependency(i), seen, set);
  f->CopyTo(set.add_file());
}

}  // namespace

mcap::Bytes file_descriptor_set(const google::protobuf::Descriptor* descriptor) {
  google::protobuf::FileDescriptorSet set;
  std::set<std::string> seen;
  add_file(descriptor->file(), seen, set);
  const std::string s = set.SerializeAsString();
  return mcap::Bytes(s.begin(), s.end());
}

}  // namespace sintonia::recorder
