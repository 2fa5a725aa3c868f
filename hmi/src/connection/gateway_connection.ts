// The Foxglove WebSocket client of cdpr-gateway: connects with the token, subscribes to the HMI's
// channels (SERVER_TOPICS; the gateway's Foxglove well-known channels are for Foxglove) and decodes
// each with its own advertised schema, advertises the client channels the role may use, publishes
// operator input as Protobuf and reconnects with backoff.
import { FoxgloveClient } from "@foxglove/ws-protocol";
import type { Channel, IWebSocket, MessageData, ServerInfo, StatusMessage } from "@foxglove/ws-protocol";

import { CLIENT_TOPICS, SERVER_TOPICS, type ClientTopicKey } from "../model/messages";
import { backoffDelayMs, redactToken } from "./url";
import { SchemaCache, decodeMessage, encodeMessage, type Type } from "./schema";

const HMI_TOPICS: ReadonlySet<string> = new Set(Object.values(SERVER_TOPICS));

export type ConnectionPhase = "idle" | "connecting" | "connected" | "waiting" | "stopped";

export interface ConnectionInfo {
  phase: ConnectionPhase;
  detail: string; // plain-language explanation for the operator
  attempt: number; // failed attempts since the last good connection
  serverName: string;
}

export interface GatewayConnectionOptions {
  url: () => string;
  onInfo: (info: ConnectionInfo) => void;
  onMessage: (topic: string, message: unknown, receiveTimeMs: number) => void;
  onStatus: (level: "info" | "warning" | "error", text: string) => void;
  createWebSocket?: (url: string, protocols: string[]) => IWebSocket;
}

/** SafetyCommand{action: SAFETY_ACTION_ESTOP}: sent even before any schema arrived. */
const ESTOP_BYTES = new Uint8Array([0x08, 0x01]);

interface ServerChannel {
  channel: Channel;
  type: Type | null;
}

export class GatewayConnection {
  private readonly options: GatewayConnectionOptions;
  private readonly schemas = new SchemaCache();
  private client: FoxgloveClient | null = null;
  private channels = new Map<number, ServerChannel>(); // by channel id
  private subscriptions = new Map<number, ServerChannel>(); // by subscription id
  private clientChannels = new Map<ClientTopicKey, number>(); // advertised client channel ids
  private wanted = new Set<ClientTopicKey>(["safety"]);
  private canPublish = false;
  private attempt = 0;
  private timer: ReturnType<typeof setTimeout> | null = null;
  private stopped = true;
  private info: ConnectionInfo = { phase: "idle", detail: "Not connected", attempt: 0, serverName: "" };
  private everOpened = false;

  constructor(options: GatewayConnectionOptions) {
    this.options = options;
  }

  get connectionInfo(): ConnectionInfo {
    return this.info;
  }

  start(): void {
    this.stopped = false;
    this.connect();
  }

  stop(): void {
    this.stopped = true;
    if (this.timer) {
      clearTimeout(this.timer);
      this.timer = null;
    }
    this.client?.close();
    this.client = null;
    this.setInfo("stopped", "Disconnected");
  }

  /** Client channels to advertise (the role decides; e-stop is always wanted). */
  setWantedChannels(keys: ClientTopicKey[]): void {
    this.wanted = new Set<ClientTopicKey>(["safety", ...keys]);
    this.syncClientChannels();
  }

  isConnected(): boolean {
    return this.info.phase === "connected";
  }

  /** Encodes and sends one message on a client channel; false when it could not be sent. */
  publish(key: ClientTopicKey, value: object): boolean {
    const client = this.client;
    const channelId = this.clientChannels.get(key);
    if (!client || channelId === undefined || this.info.phase !== "connected") {
      return false;
    }
    const type = this.clientType(key);
    let bytes: Uint8Array;
    if (type) {
      bytes = encodeMessage(type, value);
    } else if (key === "safety" && (value as { action?: string }).action === "SAFETY_ACTION_ESTOP") {
      bytes = ESTOP_BYTES;
    } else {
      return false;
    }
    try {
      client.sendMessage(channelId, bytes);
      return true;
    } catch {
      return false;
    }
  }

  private clientType(key: ClientTopicKey): Type | null {
    const root = this.schemas.anyRoot();
    if (!root) {
      return null;
    }
    try {
      return root.lookupType(CLIENT_TOPICS[key].schemaName);
    } catch {
      return null;
    }
  }

  private setInfo(phase: ConnectionPhase, detail: string): void {
    this.info = { ...this.info, phase, detail, attempt: this.attempt };
    this.options.onInfo(this.info);
  }

  private connect(): void {
    if (this.stopped) {
      return;
    }
    this.channels.clear();
    this.subscriptions.clear();
    this.clientChannels.clear();
    this.canPublish = false;
    this.everOpened = false;
    const url = this.options.url();
    this.setInfo("connecting", `Connecting to ${redactToken(url)}`);
    let ws: IWebSocket;
    try {
      const protocols = [FoxgloveClient.SUPPORTED_SUBPROTOCOL];
      ws = this.options.createWebSocket
        ? this.options.createWebSocket(url, protocols)
        : (new WebSocket(url, protocols) as unknown as IWebSocket);
    } catch (error) {
      this.scheduleReconnect(`Cannot open the connection: ${String(error)}`);
      return;
    }
    const client = new FoxgloveClient({ ws });
    this.client = client;
    client.on("open", () => {
      if (this.client !== client) return;
      this.everOpened = true;
    });
    client.on("serverInfo", (serverInfo: ServerInfo) => {
      if (this.client !== client) return;
      this.attempt = 0;
      this.info.serverName = serverInfo.name;
      this.canPublish = serverInfo.capabilities.includes("clientPublish");
      this.setInfo("connected", `Connected to ${serverInfo.name}`);
      this.syncClientChannels();
    });
    client.on("advertise", (channels: Channel[]) => {
      if (this.client !== client) return;
      for (const channel of channels) {
        this.addChannel(client, channel);
      }
      // Client messages are encoded with the server's schema: re-check what could not be encoded.
      this.syncClientChannels();
    });
    client.on("unadvertise", (ids: number[]) => {
      if (this.client !== client) return;
      for (const id of ids) {
        this.channels.delete(id);
        for (const [subscriptionId, entry] of this.subscriptions) {
          if (entry.channel.id === id) this.subscriptions.delete(subscriptionId);
        }
      }
    });
    client.on("message", (event: MessageData) => {
      if (this.client !== client) return;
      const entry = this.subscriptions.get(event.subscriptionId);
      if (!entry?.type) return;
      const data = new Uint8Array(event.data.buffer, event.data.byteOffset, event.data.byteLength);
      let decoded: unknown;
      try {
        decoded = decodeMessage(entry.type, data);
      } catch (error) {
        this.options.onStatus("warning", `Could not decode ${entry.channel.topic}: ${String(error)}`);
        return;
      }
      this.options.onMessage(entry.channel.topic, decoded, performance.now());
    });
    client.on("status", (status: StatusMessage) => {
      if (this.client !== client) return;
      const level = status.level === 2 ? "error" : status.level === 1 ? "warning" : "info";
      this.options.onStatus(level, status.message);
    });
    client.on("error", () => {
      // The close event that follows carries the explanation.
    });
    client.on("close", (event: CloseEvent) => {
      if (this.client !== client) return;
      this.client = null;
      let why: string;
      if (!this.everOpened) {
        why = "The gateway did not accept the connection (gateway not running, or the access token is missing or wrong)";
      } else if (event.code === 1008 || event.code === 1003 || event.code === 1009) {
        why = `The gateway closed the connection: ${event.reason || `code ${event.code}`}`;
      } else {
        why = `Connection lost${event.reason ? `: ${event.reason}` : ""}`;
      }
      this.scheduleReconnect(why);
    });
  }

  private addChannel(client: FoxgloveClient, channel: Channel): void {
    if (!HMI_TOPICS.has(channel.topic)) return; // not a channel the HMI shows
    let type: Type | null = null;
    if (channel.encoding === "protobuf" && channel.schemaEncoding !== "jsonschema") {
      try {
        type = this.schemas.type(channel.schema, channel.schemaName);
      } catch (error) {
        this.options.onStatus("warning", `Cannot read the schema of ${channel.topic}: ${String(error)}`);
      }
    }
    const entry: ServerChannel = { channel, type };
    this.channels.set(channel.id, entry);
    if (type) {
      const subscriptionId = client.subscribe(channel.id);
      this.subscriptions.set(subscriptionId, entry);
    }
  }

  private syncClientChannels(): void {
    const client = this.client;
    if (!client || !this.canPublish || this.info.phase !== "connected") {
      return;
    }
    for (const key of Object.keys(CLIENT_TOPICS) as ClientTopicKey[]) {
      const id = this.clientChannels.get(key);
      if (this.wanted.has(key) && id === undefined) {
        const { topic, schemaName } = CLIENT_TOPICS[key];
        this.clientChannels.set(key, client.advertise({ topic, encoding: "protobuf", schemaName }));
      } else if (!this.wanted.has(key) && id !== undefined) {
        client.unadvertise(id);
        this.clientChannels.delete(key);
      }
    }
  }

  private scheduleReconnect(why: string): void {
    if (this.stopped) {
      return;
    }
    const delay = backoffDelayMs(this.attempt);
    this.attempt += 1;
    this.setInfo("waiting", `${why}. Retrying in ${(delay / 1000).toFixed(1)} s`);
    this.timer = setTimeout(() => {
      this.timer = null;
      this.connect();
    }, delay);
  }
}
