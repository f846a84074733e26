"""web/js modules run in chromium against known inputs: the SSE parser, the progress model, boundary loops, the zip."""

from __future__ import annotations

import io
import zipfile

import pytest


@pytest.fixture
def harness(page, static_server):
    page.goto(f"{static_server}/__harness__.html")
    yield page
    assert page.console.errors == []


def test_sse_parser_joins_chunks_split_anywhere(harness):
    stream = (
        ": keep-alive\n\n"
        "id: 1\nevent: stage_started\ndata: {\"stage\": \"parse\"}\n\n"
        "id: 2\r\nevent: progress\r\ndata: {\"stage\": \"parse\",\r\ndata:  \"progress\": 0.5}\r\n\r\n"
        "id: 3\ndata: plain\n\n"
        "id: 4\nevent: preview\ndata: {\"artifact\": \"preview.png\"}"  # no blank line yet: incomplete
    )
    events = harness.evaluate(
        """async (stream) => {
            const { SseParser } = await import('/js/sse.js');
            const parser = new SseParser();
            const out = [];
            // Feed 7 characters at a time so lines and CRLF pairs are cut mid-way.
            for (let i = 0; i < stream.length; i += 7) out.push(...parser.push(stream.slice(i, i + 7)));
            return { out, pending: parser.buffer };
        }""",
        stream,
    )
    assert events["out"] == [
        {"id": "1", "event": "stage_started", "data": '{"stage": "parse"}'},
        {"id": "2", "event": "progress", "data": '{"stage": "parse",\n "progress": 0.5}'},
        {"id": "3", "event": "message", "data": "plain"},
    ]
    assert events["pending"].startswith("id: 4")


def test_progress_model_follows_stages_and_estimates_time_left(harness):
    result = harness.evaluate(
        """async () => {
            const p = await import('/js/progress.js');
            const m = p.modelFromJob({ id: 'j1', prompt: 'a red t-shirt', state: 'queued', queue_position: 2,
                                       stages: ['parse', 'template', 'export'], created_at: '2026-01-01T00:00:00' });
            const t0 = Date.parse('2026-01-01T00:00:00Z');
            const snaps = [];
            const step = (type, data, s) => { p.applyEvent(m, type, data, t0 + s * 1000);
              snaps.push({ state: m.state, overall: m.overall, current: m.current,
                           statuses: m.stages.map((x) => x.status).join(',') }); };
            step('stage_started', { stage: 'parse' }, 0);
            step('stage_finished', { stage: 'parse', seconds: 1.5 }, 1.5);
            step('stage_started', { stage: 'template' }, 1.5);
            step('progress', { stage: 'template', progress: 0.5 }, 3);
            const left = p.secondsLeft(m, t0 + 3000);
            step('progress', { stage: 'template', progress: 0.25 }, 3.5);  // late, lower: must not go back
            step('preview', { stage: 'template', artifact: 'template.png' }, 4);
            step('preview', { stage: 'template', artifact: 'template.png' }, 4);
            step('stage_finished', { stage: 'template' }, 5);
            step('state', { state: 'succeeded' }, 6);
            return { snaps, left, previews: m.previews, elapsed: p.elapsedSeconds(m, t0 + 60000),
                     templateSeconds: m.stages[1].seconds, leftAfter: p.secondsLeft(m, t0 + 7000),
                     fmt: [p.formatSeconds(42.4), p.formatSeconds(185), p.formatSeconds(3720)] };
        }"""
    )
    snaps = result["snaps"]
    assert snaps[0] == {"state": "running", "overall": 0, "current": "parse", "statuses": "running,pending,pending"}
    assert snaps[1]["overall"] == pytest.approx(1 / 3)
    assert snaps[3]["overall"] == pytest.approx(1.5 / 3)
    # Half done after 3 s: as long again left.
    assert result["left"] == pytest.approx(3.0)
    overalls = [s["overall"] for s in snaps]
    assert overalls == sorted(overalls), "overall progress went backwards"
    assert snaps[-1] == {"state": "succeeded", "overall": 1, "current": "template", "statuses": "done,done,done"}
    assert result["previews"] == [{"artifact": "template.png", "stage": "template", "file": "template.png"}]
    assert result["templateSeconds"] == pytest.approx(3.5)
    assert result["elapsed"] == pytest.approx(6.0), "elapsed must stop when the job ends"
    assert result["leftAfter"] is None
    assert result["fmt"] == ["42 s", "3 min 05 s", "1 h 02 min"]


def test_progress_model_reads_the_service_payloads(harness):
    # As api/routes/events.py sends them: "progress" is overall, "stage_progress" is within the stage; the record
    # lists every planned stage with its run state.
    result = harness.evaluate(
        """async () => {
            const p = await import('/js/progress.js');
            const m = p.modelFromJob({ id: 'j3', state: 'running', stage: 'template', progress: 0.4,
                stage_progress: 0.2, started_at: '2026-01-01T00:00:00Z',
                stages: [{ name: 'parse', state: 'succeeded', seconds: 0.5 }, { name: 'template', state: 'running' },
                         { name: 'export', state: 'pending' }] });
            const start = m.stages.map((s) => [s.name, s.status, s.progress, s.seconds]);
            p.applyEvent(m, 'progress', { type: 'progress', stage: 'template', stage_progress: 0.5, progress: 0.5,
                                          message: 'fitting the body' });
            const mid = { overall: m.overall, template: m.stages[1].progress, message: m.stages[1].message };
            p.applyEvent(m, 'stage_finished', { stage: 'template', seconds: 2.0, progress: 0.6667 });
            p.applyEvent(m, 'preview', { stage: 'export', artifact: 'export/preview-1-preview.png',
                                         file: 'preview.png', progress: 0.7 });
            return { start, mid, overall: m.overall, previews: m.previews };
        }"""
    )
    assert result["start"] == [
        ["parse", "done", 1, 0.5],
        ["template", "running", 0.2, None],
        ["export", "pending", 0, None],
    ]
    assert result["mid"] == {"overall": 0.5, "template": 0.5, "message": "fitting the body"}
    assert result["overall"] == pytest.approx(0.7)
    assert result["previews"] == [
        {"artifact": "export/preview-1-preview.png", "stage": "export", "file": "preview.png"}
    ]


def test_replayed_stream_does_not_undo_the_record(harness):
    # After a reload the stream replays from its first event; the record read just before is newer.
    result = harness.evaluate(
        """async () => {
            const p = await import('/js/progress.js');
            const replay = [['state', { state: 'queued', progress: 0 }], ['state', { state: 'running', progress: 0 }],
                ['stage_started', { stage: 'parse', attempt: 1, progress: 0 }],
                ['progress', { stage: 'parse', stage_progress: 0.5, progress: 0.25 }],
                ['stage_finished', { stage: 'parse', seconds: 1, progress: 0.5 }],
                ['stage_started', { stage: 'export', attempt: 1, progress: 0.5 }],
                ['preview', { stage: 'export', artifact: 'export/preview-1-preview.png', file: 'preview.png' }]];
            const seen = (record) => {
                const m = p.modelFromJob(record);
                const states = [];
                for (const [type, data] of replay) {
                    p.applyEvent(m, type, data);
                    states.push([m.state, ...m.stages.map((s) => s.status)].join(' '));
                }
                return { states: [...new Set(states)], previews: m.previews.length, overall: m.overall };
            };
            const stages = (a, b) => [{ name: 'parse', state: a }, { name: 'export', state: b }];
            return {
                ended: seen({ id: 'a', state: 'succeeded', progress: 1, stages: stages('succeeded', 'succeeded') }),
                running: seen({ id: 'b', state: 'running', stage: 'export', progress: 0.6, stage_progress: 0.2,
                                stages: stages('succeeded', 'running') }),
            };
        }"""
    )
    assert result["ended"] == {"states": ["succeeded done done"], "previews": 1, "overall": 1}
    assert result["running"]["states"] == ["running done running"]
    assert result["running"]["overall"] == pytest.approx(0.6)


def test_progress_model_shows_failure_with_its_stage(harness):
    result = harness.evaluate(
        """async () => {
            const p = await import('/js/progress.js');
            const m = p.modelFromJob({ id: 'j2', state: 'running', stage: 'template', progress: 0.4 });
            p.applyEvent(m, 'stage_started', { stage: 'template' });
            p.applyEvent(m, 'state', { state: 'failed',
                error: { code: 'invalid_input', message: 'prompt: no garment named', stage: 'template' } });
            return { state: m.state, error: m.error, statuses: m.stages.map((s) => [s.name, s.status]),
                     overall: m.overall };
        }"""
    )
    assert result["state"] == "failed"
    assert result["error"]["code"] == "invalid_input"
    assert result["statuses"] == [["template", "failed"]]
    assert result["overall"] == pytest.approx(0.4), "the server's overall figure from the record is kept"


def test_boundary_loops_of_open_tube_with_uv_seam(harness):
    # A tube open at both ends (a skirt's waist and hem), 16 around by 4 high, with the seam column duplicated as a
    # UV seam would: welding must keep the seam from counting as a boundary.
    result = harness.evaluate(
        """async () => {
            const { boundaryLoops, labelLoops, openingsFromExtras } = await import('/js/openings.js');
            const around = 16, rows = 5, positions = [], index = [];
            for (let r = 0; r < rows; r++) for (let a = 0; a <= around; a++) {
                const t = (a % around) / around * 2 * Math.PI;
                positions.push(0.2 * Math.cos(t), 0.6 + 0.1 * r, 0.2 * Math.sin(t));
            }
            const v = (r, a) => r * (around + 1) + a;
            for (let r = 0; r + 1 < rows; r++) for (let a = 0; a < around; a++) {
                index.push(v(r, a), v(r + 1, a), v(r, a + 1), v(r, a + 1), v(r + 1, a), v(r + 1, a + 1));
            }
            const loops = boundaryLoops(new Float32Array(positions), new Uint32Array(index));
            const labelled = openingsFromExtras({ openings: {
                waist: { center: [0, 1.0, 0] }, hem: [[0.2, 0.6, 0], [-0.2, 0.6, 0]] } });
            const named = labelLoops(loops, labelled);
            return named.map((l) => ({ label: l.label, n: l.points.length, y: l.centroid[1], length: l.length }));
        }"""
    )
    assert len(result) == 2
    assert sorted(r["label"] for r in result) == ["hem", "waist"]
    for loop in result:
        assert loop["n"] == 16
        # A 16-gon of radius 0.2: perimeter 32 * 0.2 * sin(pi / 16).
        assert loop["length"] == pytest.approx(32 * 0.2 * 0.19509032, rel=1e-5)
    by_label = {r["label"]: r["y"] for r in result}
    assert by_label == {"waist": pytest.approx(1.0), "hem": pytest.approx(0.6)}


def test_boundary_loops_ignore_face_winding(harness):
    # The same open tube with every other triangle wound the other way: still two loops of 12, none at the seam.
    counts = harness.evaluate(
        """async () => {
            const { boundaryLoops } = await import('/js/openings.js');
            const around = 12, rows = 3, positions = [], index = [];
            for (let r = 0; r < rows; r++) for (let a = 0; a < around; a++) {
                const t = a / around * 2 * Math.PI;
                positions.push(Math.cos(t), r, Math.sin(t));
            }
            const v = (r, a) => r * around + (a % around);
            for (let r = 0; r + 1 < rows; r++) for (let a = 0; a < around; a++) {
                index.push(v(r, a), v(r + 1, a), v(r, a + 1));
                index.push(v(r + 1, a), v(r, a + 1), v(r + 1, a + 1));  // reversed winding
            }
            return boundaryLoops(new Float32Array(positions), new Uint32Array(index)).map((l) => l.points.length);
        }"""
    )
    assert counts == [12, 12]


def test_boundary_loops_of_closed_surface_is_empty(harness):
    loops = harness.evaluate(
        """async () => {
            const { boundaryLoops } = await import('/js/openings.js');
            const p = new Float32Array([0,0,0, 1,0,0, 0,1,0, 0,0,1]);
            const tetra = new Uint16Array([0,2,1, 0,1,3, 0,3,2, 1,2,3]);
            return [boundaryLoops(p, tetra).length, boundaryLoops(p, tetra.slice(0, 9)).length];
        }"""
    )
    assert loops == [0, 1]


def test_stored_zip_reads_back_in_python(harness):
    payload = harness.evaluate(
        """async () => {
            const { storedZip, mtlTextureNames, crc32 } = await import('/js/zip.js');
            const enc = new TextEncoder();
            const mtl = 'newmtl garment\\nKd 1 1 1\\nmap_Kd -bm 1.0 garment.png\\nmap_Bump garment_normal.png\\n';
            const png = new Uint8Array(300).map((_, i) => (i * 37) % 256);
            const zip = storedZip([
                { name: 'garment.obj', bytes: enc.encode('v 0 0 0\\nv 1 0 0\\nv 0 1 0\\nf 1 2 3\\n') },
                { name: 'garment.mtl', bytes: enc.encode(mtl) },
                { name: 'garment.png', bytes: png },
            ]);
            return { zip: Array.from(zip), textures: mtlTextureNames(mtl), crc: crc32(enc.encode('123456789')) };
        }"""
    )
    assert payload["crc"] == 0xCBF43926  # the CRC-32 check value
    assert payload["textures"] == ["garment.png", "garment_normal.png"]
    archive = zipfile.ZipFile(io.BytesIO(bytes(payload["zip"])))
    assert archive.testzip() is None  # every entry's CRC matches its bytes
    assert archive.namelist() == ["garment.obj", "garment.mtl", "garment.png"]
    assert archive.read("garment.obj") == b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
    assert archive.read("garment.png") == bytes((i * 37) % 256 for i in range(300))


def test_progress_model_shows_a_queued_next_stage_as_waiting(harness):
    # GET /v1/jobs/{id}'s "waiting" and the live "waiting" event (api/routes/events.py), then the stage's start.
    result = harness.evaluate(
        """async () => {
            const p = await import('/js/progress.js');
            const m = p.modelFromJob({ id: 'j4', state: 'running', stage: 'template', progress: 0.3333,
                queue_position: 3, waiting: { stage: 'template', queue: 'cpu', position: 3, ahead: 3, eta_s: 95 },
                stages: [{ name: 'parse', state: 'succeeded', seconds: 0.5 }, { name: 'template', state: 'queued' },
                         { name: 'export', state: 'pending' }] });
            const fromRecord = [p.waitingText(m.waiting), m.queuePosition, m.stages.map((s) => s.status).join(',')];
            p.applyEvent(m, 'stage_started', { stage: 'parse', attempt: 1, progress: 0 });  // replayed: still waiting
            const afterReplay = p.waitingText(m.waiting);
            p.applyEvent(m, 'waiting', { type: 'waiting', stage: 'template', queue: 'cpu', position: 2, ahead: 2,
                                         eta_s: 40.2, progress: 0.3333 });
            const live = [p.waitingText(m.waiting), m.queuePosition];
            p.applyEvent(m, 'stage_started', { stage: 'template', attempt: 1, progress: 0.3333 });
            return { fromRecord, afterReplay, live, started: [m.waiting, m.stages[1].status, p.waitingText(null)] };
        }"""
    )
    assert result["fromRecord"] == ["template: waiting (3 ahead, ~1 min 35 s)", 3, "done,waiting,pending"]
    assert result["afterReplay"] == "template: waiting (3 ahead, ~1 min 35 s)"
    assert result["live"] == ["template: waiting (2 ahead, ~40 s)", 2]
    assert result["started"] == [None, "running", ""]


def test_progress_model_lets_an_ended_job_go_once(harness):
    # deleted / expired come after an end (a DELETE of a finished job); nothing moves a gone job back
    result = harness.evaluate(
        """async () => {
            const p = await import('/js/progress.js');
            const m = p.modelFromJob({ id: 'j3', state: 'succeeded', progress: 1, stages: [] });
            p.applyEvent(m, 'state', { state: 'running', progress: 0.5 });
            const replayed = m.state;
            p.applyEvent(m, 'state', { state: 'deleted', progress: 1 });
            const gone = m.state;
            p.applyEvent(m, 'state', { state: 'expired', progress: 1 });
            return { replayed, gone, last: m.state, terminal: p.TERMINAL_STATES.has('expired') };
        }"""
    )
    assert result == {"replayed": "succeeded", "gone": "deleted", "last": "deleted", "terminal": True}
