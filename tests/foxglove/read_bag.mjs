// Reads a vines MCAP file the way Foxglove does: @mcap/core's indexed reader (summary CRC
// checked at initialization, chunk CRCs on read), the ros2msg schemas parsed by
// @foxglove/rosmsg and the CDR messages decoded by @foxglove/rosmsg2-serialization.
// A stream reader pass also checks the chunk and data-section CRCs in file order.
//
//   npm ci --prefix tests/foxglove && node tests/foxglove/read_bag.mjs BAG_0.mcap
//
// Prints one JSON object: the profile, messages per topic, and every state sample as
// [sec, nanosec, log time, position[0], velocity[0]] (tests/test_bag_foxglove.py compares
// them with what Python reads). Exit code 1 and the error on stderr if anything fails.
import { open } from "node:fs/promises";
import { readFileSync } from "node:fs";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import { decompress } from "fzstd";

const decompressHandlers = { zstd: (data, size) => decompress(data, new Uint8Array(Number(size))) };

class FileReadable {
  constructor(handle, size) {
    this.handle = handle;
    this.fileSize = size;
  }
  async size() {
    return BigInt(this.fileSize);
  }
  async read(offset, length) {
    const buffer = new Uint8Array(Number(length));
    await this.handle.read(buffer, 0, Number(length), Number(offset));
    return buffer;
  }
}

async function main(path) {
  const handle = await open(path, "r");
  const { size } = await handle.stat();
  const reader = await McapIndexedReader.Initialize({
    readable: new FileReadable(handle, size),
    decompressHandlers,
  });
  const decoders = new Map();
  for (const [id, channel] of reader.channelsById) {
    const schema = reader.schemasById.get(channel.schemaId);
    if (schema.encoding !== "ros2msg" || channel.messageEncoding !== "cdr") {
      throw new Error(`channel ${channel.topic}: ${schema.encoding}/${channel.messageEncoding}`);
    }
    const definition = parse(new TextDecoder().decode(schema.data), { ros2: true });
    decoders.set(id, new MessageReader(definition));
  }
  const counts = {};
  const states = [];
  for await (const message of reader.readMessages({ validateCrcs: true })) {
    const channel = reader.channelsById.get(message.channelId);
    const decoded = decoders.get(message.channelId).readMessage(message.data);
    counts[channel.topic] = (counts[channel.topic] ?? 0) + 1;
    if (channel.topic === "/vines/plant/state") {
      const stamp = decoded.header.stamp;
      states.push([stamp.sec, stamp.nanosec, Number(message.logTime), decoded.position[0], decoded.velocity[0]]);
    }
  }
  await handle.close();

  const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  stream.append(readFileSync(path));
  let records = 0;
  for (let record; (record = stream.nextRecord()); ) {
    records += 1;
  }
  if (!stream.done()) {
    throw new Error("the stream reader did not reach the end of the file");
  }
  const rosbag2 = reader.metadataIndexes.some((index) => index.name === "rosbag2");
  console.log(JSON.stringify({ profile: reader.header.profile, rosbag2, counts, records, states }));
}

main(process.argv[2]).catch((error) => {
  console.error(`read_bag.mjs: ${error.message}`);
  process.exit(1);
});
