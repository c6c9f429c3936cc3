// The page script of jointdq's report.html (embedded as is, after Chart.js and the viewer
// bundle): draws the charts from the report JSON embedded in the page and starts the 3D view.
//
// Completion markers: each <figure data-chart> becomes "ok", "empty" (no data) or
// "error: ..."; <body data-charts> becomes "ok" when no chart is pending or failed, and
// <body data-viewer> is set by the viewer ("ok" or "error: ...").
(function () {
  'use strict';
  var body = document.body;
  var report = {};
  try {
    report = JSON.parse(document.getElementById('report-data').textContent) || {};
  } catch (e) {
    body.dataset.charts = 'error: the report JSON does not parse: ' + e.message;
  }

  function isNumber(v) {
    return typeof v === 'number' && isFinite(v);
  }

  function updateCharts() {
    var status = 'ok';
    document.querySelectorAll('figure[data-chart]').forEach(function (figure) {
      var s = figure.dataset.chart;
      if (s === 'pending') status = 'pending';
      else if (s.indexOf('error') === 0 && status === 'ok') status = 'error';
    });
    body.dataset.charts = status;
  }

  function finish(figure, status) {
    figure.dataset.chart = status;
    updateCharts();
  }

  // build() returns a Chart.js configuration, or null when there is nothing to draw.
  function chart(id, build) {
    var figure = document.getElementById(id);
    if (!figure) return;
    try {
      if (typeof Chart === 'undefined') throw new Error('Chart.js did not load');
      var config = build();
      if (!config) {
        figure.querySelector('canvas').remove();
        finish(figure, 'empty');
        return;
      }
      config.options = Object.assign(
          {animation: false, responsive: true, maintainAspectRatio: false}, config.options);
      config.plugins = [{
        id: 'jointdqDone',
        afterRender: function () {
          if (figure.dataset.chart === 'pending') finish(figure, 'ok');
        },
      }];
      new Chart(figure.querySelector('canvas'), config);
    } catch (e) {
      finish(figure, 'error: ' + e.message);
    }
  }

  // The paper's Fig. 12: JDI against the red threshold, with the acceptance limit.
  chart('sweep-chart', function () {
    var sweep = (Array.isArray(report.sweep) ? report.sweep : []).filter(function (p) {
      return p && isNumber(p.threshold) && isNumber(p.jdi_percent);
    });
    if (sweep.length === 0) return null;
    sweep.sort(function (a, b) { return a.threshold - b.threshold; });
    var lo = sweep[0].threshold, hi = sweep[sweep.length - 1].threshold;
    var datasets = [{
      label: 'JDI (%)',
      data: sweep.map(function (p) { return {x: p.threshold, y: p.jdi_percent}; }),
      borderColor: '#1f5fa8',
      backgroundColor: '#1f5fa8',
      pointRadius: 3,
    }];
    if (isNumber(report.accept_below_percent)) {
      datasets.push({
        label: 'acceptance limit (JDI < ' + report.accept_below_percent + ' %)',
        data: [{x: lo, y: report.accept_below_percent}, {x: hi, y: report.accept_below_percent}],
        borderColor: '#c62828',
        backgroundColor: '#c62828',
        borderDash: [6, 4],
        pointRadius: 0,
      });
    }
    var red = report.jdi && report.jdi.red;
    var own = red && isNumber(red.jdi_percent) ? red.jdi_percent :
        (report.decided_by === 'red' ? report.jdi_percent : undefined);
    if (isNumber(report.threshold) && isNumber(own)) {
      datasets.push({
        label: 'this report (t = ' + report.threshold + ')',
        data: [{x: report.threshold, y: own}],
        borderColor: '#000',
        backgroundColor: '#f9a825',
        pointRadius: 7,
        pointStyle: 'rectRot',
        showLine: false,
      });
    }
    return {
      type: 'line',
      data: {datasets: datasets},
      options: {
        scales: {
          x: {type: 'linear', title: {display: true, text: 'red threshold t'}},
          y: {beginAtZero: true, title: {display: true, text: 'JDI (%)'}},
        },
      },
    };
  });

  chart('timings-chart', function () {
    var t = report.timings_s;
    if (!t || typeof t !== 'object') return null;
    // Pipeline order first (as the report's table), then any other stage by name.
    var order = ['frames', 'segment', 'reconstruct', 'quantify', 'report'];
    var rank = function (k) { var i = order.indexOf(k); return i < 0 ? order.length : i; };
    var stages = Object.keys(t).filter(function (k) { return k !== 'total' && isNumber(t[k]); });
    stages.sort(function (a, b) { return rank(a) - rank(b) || (a < b ? -1 : a > b ? 1 : 0); });
    if (stages.length === 0) return null;
    return {
      type: 'bar',
      data: {
        labels: stages,
        datasets: [{
          label: 'seconds',
          data: stages.map(function (k) { return t[k]; }),
          backgroundColor: '#607d8b',
        }],
      },
      options: {
        indexAxis: 'y',
        plugins: {legend: {display: false}},
        scales: {x: {beginAtZero: true, title: {display: true, text: 'seconds'}}},
      },
    };
  });
  updateCharts();

  var glb = document.getElementById('mesh-glb');
  var container = document.getElementById('viewer');
  if (glb && container) {
    if (typeof JointdqViewer === 'undefined') {
      body.dataset.viewer = 'error: the 3D viewer did not load';
    } else {
      JointdqViewer.show(container, glb.textContent.trim(),
                         {shadedToggle: document.getElementById('viewer-shaded')});
    }
  }
})();
