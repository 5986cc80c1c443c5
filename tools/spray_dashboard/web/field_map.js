// The field job on a Leaflet map: the job's boundary and zones (/api/field, drawn once), and
// spray-task's state (/api/task, polled): the vehicle, the boom with each section's actual state,
// the coverage painted from that state, the mode, the GNSS fault and the job totals. Vector
// layers only: no tile server, nothing leaves this host.
(() => {
  'use strict';
  const $ = (id) => document.getElementById(id);
  const panel = $('field-panel');
  const POLL_MS = 200, STALE_S = 2.0;
  let map = null, boomLayer = null, vehicle = null, coverage = null, fitted = false;
  let lastEdges = null, lastOpen = null;
  const updates = { task: 0, coverage: 0 };
  window.fieldMapUpdates = updates;  // the browser test reads these
  window.fieldMapLast = { lat: null, lon: null, zones: 0, boomSegments: 0 };

  function ensureMap() {
    if (map) return;
    panel.hidden = false;
    map = L.map('field-map', { zoomControl: true, attributionControl: false, preferCanvas: true });
    map.setView([0, 0], 2);
    coverage = L.layerGroup().addTo(map);
    boomLayer = L.layerGroup().addTo(map);
  }

  function zoneColour(rate, max) {
    if (rate <= 0) return '#3b7dd8';                     // 0-rate (buffer): blue
    const f = Math.min(1, rate / Math.max(max, 1));
    return `rgb(${Math.round(60 + 150 * f)}, ${Math.round(170 - 60 * f)}, 60)`;
  }

  async function loadField() {
    try {
      const r = await fetch('/api/field', { cache: 'no-store' });
      if (!r.ok) return false;
      const fc = await r.json();
      ensureMap();
      $('field-name').textContent = fc.field_name || '';
      const max = Math.max(...fc.features.filter((f) => f.properties.kind === 'zone').map((f) => f.properties.rate_lpha), 1);
      const layer = L.geoJSON(fc, {
        style: (f) => f.properties.kind === 'boundary'
          ? { color: '#111', weight: 3, fill: false }
          : { color: '#555', weight: 1, fillColor: zoneColour(f.properties.rate_lpha, max), fillOpacity: 0.35 },
        onEachFeature: (f, l) => {
          if (f.properties.kind === 'zone') l.bindTooltip(`${f.properties.name}: ${f.properties.rate_lpha} L/ha`);
        },
      }).addTo(map);
      layer.bringToBack();
      window.fieldMapLast.zones = fc.features.filter((f) => f.properties.kind === 'zone').length;
      map.fitBounds(layer.getBounds(), { padding: [10, 10] });
      fitted = true;
      return true;
    } catch (e) {
      return false;
    }
  }

  // Coverage: the quad each open section swept since the last state (its actual state).
  function paint(edges, open) {
    if (!lastEdges || lastEdges.length !== edges.length || !lastOpen) return;
    for (let i = 0; i + 1 < edges.length; ++i) {
      if (!open[i] || !lastOpen[i]) continue;
      const quad = [lastEdges[i], lastEdges[i + 1], edges[i + 1], edges[i]];
      L.polygon(quad, { stroke: false, fillColor: '#1c7c2c', fillOpacity: 0.45, interactive: false }).addTo(coverage);
    }
    updates.coverage += 1;
  }

  function showTask(t) {
    ensureMap();
    $('field-map').classList.toggle('stale', t.age_s > STALE_S);
    const mode = $('field-mode');
    mode.textContent = t.mode === 'auto' ? 'AUTO' : 'MANUAL';
    mode.className = 'chip ' + (t.mode === 'auto' ? 'ok' : 'warn');
    const g = $('field-gnss');
    const q = t.gnss.quality.replace('_', ' ').toUpperCase();
    if (t.gnss.fault) {
      g.textContent = `GNSS FAULT: ${t.gnss.reason} (${t.gnss.state}, ${(t.gnss.hold_left_m ?? 0).toFixed(1)} m left)`;
      g.className = 'chip bad';
    } else if (t.gnss.state === 'warning') {
      g.textContent = `GNSS ${q}: ${t.gnss.reason}`;
      g.className = 'chip warn';
    } else {
      g.textContent = `GNSS ${q}`;
      g.className = 'chip ok';
    }
    $('field-done').textContent = (t.totals.area_done_ha ?? 0).toFixed(2);
    $('field-left').textContent = (t.totals.area_left_ha ?? 0).toFixed(2);
    $('field-volume').textContent = (t.totals.volume_l ?? 0).toFixed(1);

    const edges = t.boom_edges.filter((e) => e[0] !== null && e[1] !== null);
    const open = t.sections.map((s) => s.open);
    boomLayer.clearLayers();
    if (edges.length >= 2) {
      for (let i = 0; i + 1 < edges.length; ++i) {
        L.polyline([edges[i], edges[i + 1]], {
          color: open[i] ? '#1c7c2c' : (t.sections[i].cmd ? '#e8a400' : '#b00020'), weight: 7, interactive: false,
        }).addTo(boomLayer);
      }
      window.fieldMapLast.boomSegments = edges.length - 1;
      paint(edges, open);
      lastEdges = edges;
      lastOpen = open;
    }
    if (t.vehicle.lat !== null && t.vehicle.lon !== null) {
      const ll = [t.vehicle.lat, t.vehicle.lon];
      if (!vehicle) vehicle = L.circleMarker(ll, { radius: 7, color: '#000', fillColor: '#fff', fillOpacity: 1, weight: 3 }).addTo(map);
      vehicle.setLatLng(ll);
      window.fieldMapLast.lat = ll[0];
      window.fieldMapLast.lon = ll[1];
      if (!fitted) { map.setView(ll, 18); fitted = true; }
    }
    updates.task += 1;
  }

  async function poll() {
    try {
      const r = await fetch('/api/task', { cache: 'no-store' });
      if (r.ok) showTask(await r.json());
    } catch (e) { /* the dashboard itself reports a lost connection */ }
    setTimeout(poll, POLL_MS);
  }

  if (typeof L === 'undefined') return;  // no Leaflet: no map, the rest of the page works
  loadField();
  poll();
})();
