// The VS Code client of `sdfc lsp`: starts the server over stdio for .sdf files. Everything
// else (diagnostics, hover, completion, formatting, …) comes from the server.
"use strict";

const vscode = require("vscode");
const { LanguageClient, TransportKind } = require("vscode-languageclient/node");

let client;

function activate(context) {
  const command = vscode.workspace.getConfiguration("sdfc").get("path") || "sdfc";
  const server = { command, args: ["lsp"], transport: TransportKind.stdio };
  client = new LanguageClient(
    "sdfc",
    "sdfc",
    { run: server, debug: server },
    { documentSelector: [{ scheme: "file", language: "sdf" }, { scheme: "untitled", language: "sdf" }] },
  );
  context.subscriptions.push(client);
  return client.start();
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
