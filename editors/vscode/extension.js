// Starts `spinal lsp` for .circuit files (the binary from the `spinal.server.path` setting).
const vscode = require("vscode");
const { LanguageClient } = require("vscode-languageclient/node");

let client;

function activate(context) {
  const command = vscode.workspace.getConfiguration("spinal").get("server.path") || "spinal";
  const server = { command, args: ["lsp"] };
  client = new LanguageClient(
    "spinal",
    "Spinal",
    { run: server, debug: server },
    { documentSelector: [{ scheme: "file", language: "spinal" }] }
  );
  context.subscriptions.push({ dispose: () => client && client.stop() });
  return client.start();
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
