// A small rosbridge v2 client (advertise, publish, subscribe, call_service, auth) for the
// station's pages, and the station's token (from the address's #token=..., kept for the tab).
"use strict";

const Station = (() => {
  const fragment = new URLSearchParams(location.hash.slice(1));
  if (fragment.get("token")) {
    sessionStorage.setItem("apprentice-token", fragment.get("token"));
    history.replaceState(null, "", location.pathname + location.search);
  }
  const token = () => sessionStorage.getItem("apprentice-token");

  async function sha512(text) {
    const bytes = await crypto.subtle.digest("SHA-512", new TextEncoder().encode(text));
    return Array.from(new Uint8Array(bytes), (b) => b.toString(16).padStart(2, "0")).join("");
  }

  class Ros {
    constructor(url) {
      this.url = url;
      this.handlers = new Map();   // topic -> [callback]
      this.calls = new Map();      // id -> {resolve, reject}
      this.subscribed = new Map(); // topic -> throttle_rate
      this.nextId = 1;
      this.onstatus = () => {};
      this.onconnection = () => {};
      this.authenticated = false;
      this.connect();
    }

    connect() {
      this.ws = new WebSocket(this.url);
      this.ready = new Promise((resolve) => { this._open = resolve; });
      this.ws.onopen = async () => {
        await this.authenticate();
        for (const [topic, rate] of this.subscribed) this._subscribe(topic, rate);
        this._open();
        this.onconnection(true);
      };
      this.ws.onclose = () => {
        this.onconnection(false);
        setTimeout(() => this.connect(), 1000);
      };
      this.ws.onerror = () => {};  // the close handler reconnects
      this.ws.onmessage = (event) => this.receive(JSON.parse(event.data));
    }

    async authenticate() {
      const secret = token();
      if (!secret) return;
      const rand = Math.random().toString(36).slice(2);
      const t = Math.floor(Date.now() / 1000);
      const end = t + 12 * 3600;
      const client = "browser", dest = this.url, level = "user";
      const mac = await sha512(`${secret}${client}${dest}${rand}${t}${level}${end}`);
      this.send({ op: "auth", mac, client, dest, rand, t, level, end });
      this.authenticated = true;
    }

    send(message) {
      if (this.ws.readyState === WebSocket.OPEN) this.ws.send(JSON.stringify(message));
    }

    receive(message) {
      if (message.op === "publish") {
        for (const callback of this.handlers.get(message.topic) || []) callback(message.msg);
      } else if (message.op === "service_response") {
        const call = this.calls.get(message.id);
        if (!call) return;
        this.calls.delete(message.id);
        if (message.result) call.resolve(message.values);
        else call.reject(new Error(String(message.values)));
      } else if (message.op === "status") {
        this.onstatus(message);
      }
    }

    subscribe(topic, callback, throttleMs = 0) {
      if (!this.handlers.has(topic)) this.handlers.set(topic, []);
      this.handlers.get(topic).push(callback);
      this.subscribed.set(topic, throttleMs);
      if (this.ws.readyState === WebSocket.OPEN) this._subscribe(topic, throttleMs);
    }

    _subscribe(topic, throttleMs) {
      this.send({ op: "subscribe", id: `sub:${topic}`, topic, throttle_rate: throttleMs });
    }

    publish(topic, type, msg) {
      this.send({ op: "publish", id: `pub:${this.nextId++}`, topic, type, msg });
    }

    async call(service, args = {}) {
      await this.ready;
      const id = `call:${this.nextId++}`;
      return new Promise((resolve, reject) => {
        this.calls.set(id, { resolve, reject });
        this.send({ op: "call_service", id, service, args });
      });
    }
  }

  async function connect() {
    const config = await (await fetch("/config.json")).json();
    const port = config.rosbridge_port || location.port;
    return { ros: new Ros(`ws://${location.hostname}:${port}`), config };
  }

  return { Ros, connect, token };
})();
