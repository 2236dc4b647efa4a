// Reads a vines MCAP file the way Foxglove does: @mcap/core's indexed reader (summary CRC
// checked at initialization, chunk CRCs on read), the ros2msg schemas parsed by
// @foxglove/rosmsg and the CDR messages decoded by @foxglove/rosmsg2-serialization.
// A stream reader pass also checks the chunk and data-section CRCs in file order.
//
//   npm ci --prefix tests/foxglove && node tests/foxglove/read_bag.mjs BAG_0.mcap
//
// Prints one JSON object: the profile, messages per topic, each /vines/plant/samples message
// as [log time, run label, k] and every sample in them as [t, q1, q1_dot, q2, q2_dot,
// base_force] (a k x 6 Float64MultiArray: dims run, "sample" and the six columns, read
// through its strides; tests/test_bag_foxglove.py compares them with what Python reads).
// Exit code 1 and the error on stderr if anything fails, a samples message off that layout
// included.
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

const COLUMNS = "t,q1,q1_dot,q2,q2_dot,base_force";

// Appends the k samples of a decoded samples message to `rows`; returns k.
function readSamples(decoded, rows) {
  const dims = decoded.layout.dim;
  const data = decoded.data;
  const fail = (what) => {
    throw new Error(`a /vines/plant/samples message ${what}`);
  };
  if (dims.length !== 3 || !dims[0].label.startsWith("run=") || dims[0].size !== 1) {
    fail("has no run dimension of size 1");
  }
  if (dims[1].label !== "sample" || dims[2].label !== COLUMNS || dims[2].size !== 6) {
    fail(`is not k x 6 (${COLUMNS})`);
  }
  const k = dims[1].size;
  const offset = decoded.layout.data_offset;
  if (k < 1 || dims[1].stride !== 6 * k || dims[2].stride !== 6 || data.length !== offset + 6 * k) {
    fail(`holds ${data.length} values for ${k} samples`);
  }
  for (let i = 0; i < k; i += 1) {
    const row = [];
    for (let j = 0; j < 6; j += 1) {
      row.push(data[offset + i * dims[2].stride + j]);
    }
    rows.push(row);
  }
  return k;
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
  const sampleMessages = [];
  const samples = [];
  for await (const message of reader.readMessages({ validateCrcs: true })) {
    const channel = reader.channelsById.get(message.channelId);
    const decoded = decoders.get(message.channelId).readMessage(message.data);
    counts[channel.topic] = (counts[channel.topic] ?? 0) + 1;
    if (channel.topic === "/vines/plant/samples") {
      const k = readSamples(decoded, samples);
      sampleMessages.push([Number(message.logTime), decoded.layout.dim[0].label, k]);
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
  const out = { profile: reader.header.profile, rosbag2, counts, records, sampleMessages, samples };
  console.log(JSON.stringify(out));
}

main(process.argv[2]).catch((error) => {
  console.error(`read_bag.mjs: ${error.message}`);
  process.exit(1);
});
