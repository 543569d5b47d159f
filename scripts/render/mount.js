// Mounts Foxglove Studio's <App> with an in-memory layout storage holding the layout served at
// /layout.json (id "wair", selected by ?layoutId=wair) and an in-memory app configuration. The
// data source comes from the URL: ?ds=remote-file&ds.url=…&time=<RFC 3339>.
(async () => {
  // No onboarding tooltips over the panels in the screenshot.
  localStorage.setItem(
    "studio.profile-data",
    JSON.stringify({ onboarding: { settingsTooltipShownForPanelTypes: ["3D", "Plot"] } }),
  );
  const data = await (await fetch("/layout.json")).json();
  const savedAt = new Date(0).toISOString();
  const layout = {
    id: "wair",
    name: "wair",
    permission: "CREATOR_WRITE",
    baseline: { data, savedAt },
    working: undefined,
    syncInfo: undefined,
  };
  const layoutStorage = {
    async list() { return [layout]; },
    async get(_namespace, id) { return id === layout.id ? layout : undefined; },
    async put(_namespace, l) { return l; },
    async delete() {},
    async importLayouts() {},
    async migrateUnnamespacedLayouts() {},
  };
  const values = new Map([
    ["telemetry.telemetryEnabled", false],
    ["telemetry.crashReportingEnabled", false],
    ["updates.enabled", false],
    ["ui.open-dialog-startup", false],
    ["hideSignInPrompt", true],
  ]);
  const listeners = new Map();
  const appConfiguration = {
    get: (key) => values.get(key),
    set: async (key, value) => {
      values.set(key, value);
      for (const cb of listeners.get(key) ?? []) cb(value);
    },
    addChangeListener: (key, cb) => {
      if (!listeners.has(key)) listeners.set(key, new Set());
      listeners.get(key).add(cb);
    },
    removeChangeListener: (key, cb) => listeners.get(key)?.delete(cb),
  };
  await window.initI18n();
  const h = window.React.createElement;
  window.ReactDOM.render(
    h(window.App, {
      deepLinks: [window.location.href],
      dataSources: [new window.RemoteDataSourceFactory(), new window.McapLocalDataSourceFactory()],
      appConfiguration,
      layoutStorage,
      extensionLoaders: [],
      enableGlobalCss: true,
    }),
    document.getElementById("root"),
  );
  window.wairMounted = true;
})().catch((e) => {
  console.error("wair render check: mount failed", e);
  window.wairMountError = String(e?.stack ?? e);
});
