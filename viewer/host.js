// Renders Foxglove Studio's App (the globals the studio-base bundle defines) the way its own web app
// does (packages/studio-web: Root.tsx, index.tsx of the 1.48 sources), with three things of ours:
// an in-memory layout storage whose one layout (id from ?layoutId=, default "hippo") is layout.json
// of this page's server as its baseline, an in-memory app configuration (no telemetry, no
// open-dialog at start-up, the light theme), and two data sources: a remote file
// (?ds=remote-file&ds.url=...mcap, read with HTTP range requests) and the Foxglove WebSocket protocol
// (?ds=foxglove-websocket&ds.url=ws://...). window.hippoViewer tells the driver (shoot.mjs) how far
// start-up got.
/* global App, RemoteDataSourceFactory, FoxgloveWebSocketDataSourceFactory, migrateLayout, initI18n */
"use strict";

window.hippoViewer = { rendered: false, error: undefined };

class MemoryLayoutStorage {
  constructor(layouts) {
    this.byNamespace = new Map([["local", new Map(layouts.map((l) => [l.id, l]))]]);
  }
  space(namespace) {
    if (!this.byNamespace.has(namespace)) {
      this.byNamespace.set(namespace, new Map());
    }
    return this.byNamespace.get(namespace);
  }
  async list(namespace) {
    return Array.from(this.space(namespace).values());
  }
  async get(namespace, id) {
    return this.space(namespace).get(id);
  }
  async put(namespace, layout) {
    this.space(namespace).set(layout.id, layout);
    return layout;
  }
  async delete(namespace, id) {
    this.space(namespace).delete(id);
  }
  async importLayouts({ fromNamespace, toNamespace }) {
    for (const layout of this.space(fromNamespace).values()) {
      this.space(toNamespace).set(layout.id, layout);
    }
  }
}

class MemoryAppConfiguration {
  constructor(values) {
    this.values = new Map(Object.entries(values));
    this.listeners = new Map();
  }
  get(key) {
    return this.values.get(key);
  }
  async set(key, value) {
    this.values.set(key, value);
    for (const cb of this.listeners.get(key) ?? []) {
      cb(value);
    }
  }
  addChangeListener(key, cb) {
    this.listeners.set(key, [...(this.listeners.get(key) ?? []), cb]);
  }
  removeChangeListener(key, cb) {
    this.listeners.set(key, (this.listeners.get(key) ?? []).filter((c) => c !== cb));
  }
}

async function main() {
  const url = new URL(window.location.href);
  const layoutId = url.searchParams.get("layoutId") ?? "hippo";
  const response = await fetch("layout.json", { cache: "no-store" });
  if (!response.ok) {
    throw new Error(`layout.json: HTTP ${response.status}`);
  }
  const now = new Date().toISOString();
  const layout = migrateLayout({
    id: layoutId,
    name: "hippo",
    permission: "CREATOR_WRITE",
    baseline: { data: await response.json(), savedAt: now },
  });
  const appConfiguration = new MemoryAppConfiguration({
    colorScheme: "light",
    "telemetry.telemetryEnabled": false,
    "telemetry.crashReportingEnabled": false,
    "ui.open-dialog-startup": false,
    "updates.enabled": false,
    hideSignInPrompt: true,
  });
  await initI18n();
  window.ReactDOM.render(
    window.React.createElement(App, {
      deepLinks: [window.location.href],
      dataSources: [new RemoteDataSourceFactory(), new FoxgloveWebSocketDataSourceFactory()],
      appConfiguration,
      layoutStorage: new MemoryLayoutStorage([layout]),
      extensionLoaders: [],
      enableGlobalCss: true,
    }),
    document.getElementById("root"),
    () => {
      window.hippoViewer.rendered = true;
    },
  );
}

main().catch((error) => {
  window.hippoViewer.error = String(error && error.stack ? error.stack : error);
  console.error("hippo viewer:", error);
});
