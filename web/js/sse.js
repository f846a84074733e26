// Server-Sent Events read over fetch rather than EventSource: EventSource cannot send the Bearer key, and owning the
// reconnect loop lets the page resend Last-Event-ID itself so a dropped connection misses nothing.

import { authHeaders } from "./api.js";

/**
 * Split an SSE byte stream's text into events. Feed chunks in order; complete events are returned, a partial one
 * is kept for the next chunk. Each event: {id, event, data} with data the joined "data:" lines (spec: WHATWG HTML
 * "server-sent events", the event stream interpretation).
 */
export class SseParser {
  constructor() {
    this.buffer = "";
    this.lastEventId = "";
  }

  push(chunk) {
    this.buffer += chunk;
    const events = [];
    // An event ends at a blank line; CRLF, LF and CR are all valid line ends.
    const blocks = this.buffer.split(/\r\n\r\n|\n\n|\r\r/);
    this.buffer = blocks.pop();
    for (const block of blocks) {
      const event = this.parseBlock(block);
      if (event) events.push(event);
    }
    return events;
  }

  parseBlock(block) {
    let name = "message";
    const data = [];
    let sawField = false;
    for (const line of block.split(/\r\n|\n|\r/)) {
      if (!line || line.startsWith(":")) continue; // comment lines are keep-alives
      const colon = line.indexOf(":");
      const field = colon < 0 ? line : line.slice(0, colon);
      let value = colon < 0 ? "" : line.slice(colon + 1);
      if (value.startsWith(" ")) value = value.slice(1);
      sawField = true;
      if (field === "event") name = value;
      else if (field === "data") data.push(value);
      else if (field === "id" && !value.includes("\0")) this.lastEventId = value;
    }
    if (!sawField || !data.length) return null;
    return { id: this.lastEventId, event: name, data: data.join("\n") };
  }
}

/**
 * Follow ``url`` until the server ends the stream (the job ended) or ``stop()`` is called.
 * Reconnects after a drop with Last-Event-ID, after a fixed ``retryMs`` pause (the server's "retry:" hint is not
 * needed: a job's stream lasts minutes, not days). ``lastEventId`` resumes after an event already seen.
 *
 * @param {string} url
 * @param {{onEvent: (e: {id: string, event: string, data: string}) => void, onEnd?: () => void,
 *          onError?: (err: Error) => void, retryMs?: number, maxRetries?: number, lastEventId?: string}} handlers
 * @returns {{stop: () => void, lastEventId: string}}
 */
export function followEvents(
  url,
  { onEvent, onEnd = () => {}, onError = () => {}, retryMs = 1000, maxRetries = 30, lastEventId: resumeAfter = "" },
) {
  const controller = new AbortController();
  let stopped = false;
  let lastEventId = resumeAfter;

  async function readOnce() {
    const headers = authHeaders({ Accept: "text/event-stream" });
    if (lastEventId) headers["Last-Event-ID"] = lastEventId;
    const response = await fetch(url, { headers, signal: controller.signal, cache: "no-store" });
    if (!response.ok) {
      const error = new Error(`events: HTTP ${response.status}`);
      error.status = response.status;
      throw error;
    }
    // 204: the job had already ended and everything was sent; nothing more will come.
    if (response.status === 204 || !response.body) return;
    const parser = new SseParser();
    const reader = response.body.pipeThrough(new TextDecoderStream()).getReader();
    for (;;) {
      const { value, done } = await reader.read();
      if (done) return;
      for (const event of parser.push(value)) {
        if (event.id) lastEventId = event.id;
        onEvent(event);
      }
    }
  }

  (async () => {
    let failures = 0;
    while (!stopped) {
      try {
        await readOnce();
        if (!stopped) onEnd();
        return;
      } catch (error) {
        if (stopped || error.name === "AbortError") return;
        // A 4xx will not heal by retrying (unknown job, wrong key).
        if ((error.status && error.status < 500) || ++failures > maxRetries) {
          onError(error);
          return;
        }
        await new Promise((resolve) => setTimeout(resolve, retryMs));
      }
    }
  })();

  return {
    stop() {
      stopped = true;
      controller.abort();
    },
    get lastEventId() {
      return lastEventId;
    },
  };
}
