// Dataset chunks off the wire (the recorder's DatasetChunk stream, read by the tuner): whatever
// arrives, ChunkAssembler takes what fits and refuses the rest with a reason, never crashes and
// never holds more than the dataset's size; a file it assembles has the reply's size and CRC.
#include <fuzzer/FuzzedDataProvider.h>

#include <cstddef>
#include <cstdint>

#include "sintonia/recorder/dataset_chunks.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace sr = sintonia::recorder;
  FuzzedDataProvider in(data, size);
  sr::mcap::Bytes file(in.ConsumeIntegralInRange<std::size_t>(0, 3 * sr::kChunkBytes));
  const auto seed = in.ConsumeIntegral<std::uint8_t>();
  for (std::size_t i = 0; i < file.size(); ++i) file[i] = static_cast<std::uint8_t>(i * 131 + seed);
  const std::uint32_t count = sr::chunk_count(file.size());
  sintonia::wire::DatasetReply reply;
  reply.size_bytes = file.size();
  reply.chunk_count = count;
  reply.crc32 = sr::mcap::crc32(sr::mcap::ByteView(file));
  sr::ChunkAssembler assembler;
  while (in.remaining_bytes() > 0) {
    sintonia::wire::DatasetChunk c = sr::chunk_of(file, "ds", in.ConsumeIntegralInRange<std::uint32_t>(0, count - 1));
    switch (in.ConsumeIntegralInRange<int>(0, 4)) {
      case 0: break;  // a true chunk (maybe again)
      case 1: c.index = in.ConsumeIntegral<std::uint32_t>(); break;
      case 2: c.size_bytes = in.ConsumeIntegral<std::uint64_t>(); break;
      case 3: c.count = in.ConsumeIntegral<std::uint32_t>(); break;
      case 4:
        c.data = in.ConsumeBytes<std::uint8_t>(in.ConsumeIntegralInRange<std::size_t>(0, 64));
        c.crc32 = in.ConsumeBool() ? sr::mcap::crc32(sr::mcap::ByteView(c.data)) : in.ConsumeIntegral<std::uint32_t>();
        break;
    }
    (void)assembler.add(c);
  }
  sr::mcap::Bytes out;
  if (assembler.assemble(reply, out).empty() &&
      (out.size() != reply.size_bytes || sr::mcap::crc32(sr::mcap::ByteView(out)) != reply.crc32)) {
    __builtin_trap();
  }
  return 0;
}
