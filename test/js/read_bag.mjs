// Opens an MCAP file of a rosbag2 bag with Foxglove's own readers (@mcap/core, and
// @foxglove/rosmsg + @foxglove/rosmsg2-serialization for the ros2msg schemas and CDR), as the
// Foxglove app does, and prints a JSON summary of what it decoded:
//   node read_bag.mjs FILE.mcap
// -> {"topics": {topic: {"type", "messages"}}, "markers": {...}, "robot_description": {...}}
import { readFileSync } from "node:fs";
import { McapStreamReader } from "@mcap/core";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import { decompress } from "fzstd";

const file = process.argv[2];
const reader = new McapStreamReader({
  decompressHandlers: { zstd: (buffer) => decompress(buffer) },
  validateCrcs: true,
});
reader.append(new Uint8Array(readFileSync(file)));

const schemas = new Map();
const channels = new Map();
const topics = {};
const markers = { arrays: 0, namespaces: {}, contact_adds: 0, contact_deletes: 0,
                  skin_points_max: 0, links_max: 0, frames: {} };
const description = { messages: 0, starts_with: "" };
for (let record; (record = reader.nextRecord()); ) {
  if (record.type === "Schema" && !schemas.has(record.id)) {
    schemas.set(record.id, record);
  } else if (record.type === "Channel" && !channels.has(record.id)) {   // (again in the summary)
    const schema = schemas.get(record.schemaId);
    const text = new TextDecoder().decode(schema.data);
    const definitions = parse(text, { ros2: true });
    channels.set(record.id, { topic: record.topic, type: schema.name,
                              reader: new MessageReader(definitions) });
    topics[record.topic] = { type: schema.name, messages: 0 };
  } else if (record.type === "Message") {
    const channel = channels.get(record.channelId);
    const message = channel.reader.readMessage(record.data);   // throws on a bad message
    topics[channel.topic].messages += 1;
    if (channel.topic === "/scene/markers") {
      markers.arrays += 1;
      let links = 0;
      for (const m of message.markers) {
        markers.namespaces[m.ns] = (markers.namespaces[m.ns] ?? 0) + 1;
        markers.frames[m.header.frame_id] = true;
        if (m.ns === "links") links += 1;
        if (m.ns === "taclink_skin") {
          markers.skin_points_max = Math.max(markers.skin_points_max, m.points.length);
        }
        if (m.ns === "contact_estimate") {
          if (m.action === 0) markers.contact_adds += 1;
          if (m.action === 2) markers.contact_deletes += 1;
        }
      }
      markers.links_max = Math.max(markers.links_max, links);
    } else if (channel.topic === "/robot_description") {
      description.messages += 1;
      description.starts_with = message.data.slice(0, 200);
    }
  }
}
if (!reader.done()) {
  throw new Error(`${file}: the MCAP file ended early`);
}
console.log(JSON.stringify({ topics, markers, robot_description: description }));
