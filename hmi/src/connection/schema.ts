// Protobuf schemas from the gateway's advertisements: each channel carries the base64
// FileDescriptorSet of hmi.proto; protobufjs reflection (Root.fromDescriptor) turns it into types.
import * as protobufNamespace from "protobufjs";
import * as descriptorNamespace from "protobufjs/ext/descriptor/index.js";

// protobufjs is CommonJS: bundlers and Node expose it either as the namespace or as its default.
type Protobuf = typeof protobufNamespace;
const protobuf: Protobuf = ((protobufNamespace as unknown as { default?: Protobuf }).default ??
  protobufNamespace) as Protobuf;
type Descriptor = typeof descriptorNamespace;
const descriptor: Descriptor = ((descriptorNamespace as unknown as { default?: Descriptor }).default ??
  descriptorNamespace) as Descriptor;

export type Root = protobufNamespace.Root;
export type Type = protobufNamespace.Type;

/** Options of every decode: all fields present, enums by name, 64-bit integers as numbers. */
export const TO_OBJECT_OPTIONS: protobufNamespace.IConversionOptions = {
  longs: Number,
  enums: String,
  defaults: true,
  arrays: true,
};

export function base64ToBytes(text: string): Uint8Array {
  const binary = atob(text);
  const bytes = new Uint8Array(binary.length);
  for (let i = 0; i < binary.length; ++i) {
    bytes[i] = binary.charCodeAt(i);
  }
  return bytes;
}

export function rootFromDescriptorSet(bytes: Uint8Array): Root {
  const set = descriptor.FileDescriptorSet.decode(bytes);
  const fromDescriptor = (protobuf.Root as unknown as { fromDescriptor?: (d: unknown) => Root }).fromDescriptor;
  if (!fromDescriptor) {
    throw new Error("protobufjs descriptor extension is not loaded");
  }
  return fromDescriptor.call(protobuf.Root, set);
}

/** Caches one Root per distinct advertised schema text (every channel shares the same one). */
export class SchemaCache {
  private readonly roots = new Map<string, Root>();

  root(schemaBase64: string): Root {
    let root = this.roots.get(schemaBase64);
    if (!root) {
      root = rootFromDescriptorSet(base64ToBytes(schemaBase64));
      this.roots.set(schemaBase64, root);
    }
    return root;
  }

  type(schemaBase64: string, schemaName: string): Type {
    return this.root(schemaBase64).lookupType(schemaName);
  }

  /** Any root seen so far (to encode client messages with the server's own schema). */
  anyRoot(): Root | undefined {
    return this.roots.values().next().value;
  }
}

export function decodeMessage<T>(type: Type, data: Uint8Array): T {
  return type.toObject(type.decode(data), TO_OBJECT_OPTIONS) as T;
}

/**
 * Encodes a plain object (snake_case fields, enums by name or number). Scalars at their proto3
 * default (0, false, "") are left out first, so the bytes are the canonical ones other Protobuf
 * implementations write (protobufjs would write explicitly set zeros).
 */
export function encodeMessage(type: Type, value: object): Uint8Array {
  return type.encode(type.fromObject(withoutDefaults(value) as Record<string, unknown>)).finish();
}

export function withoutDefaults(value: unknown): unknown {
  if (Array.isArray(value)) {
    return value; // repeated fields keep every element
  }
  if (value === null || typeof value !== "object") {
    return value;
  }
  const result: Record<string, unknown> = {};
  for (const [key, inner] of Object.entries(value)) {
    if (inner === undefined || inner === null || inner === 0 || inner === false || inner === "") continue;
    if (typeof inner === "string" && /^[A-Z0-9_]+_UNSPECIFIED$/.test(inner)) continue;
    result[key] = withoutDefaults(inner);
  }
  return result;
}
