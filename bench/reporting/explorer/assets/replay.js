// redbench explorer: the 3-D replay of a cell (three.js, assets/three.js). The configurations are the stored
// series; each link is placed by forward kinematics written out here from the robot's Pinocchio model (its joint
// tree: parent, placement, axis), so the drawing is what the harness measured, not a rerun. The robot is drawn
// with its model file's visual meshes where it has them (data/visual/ID.js, reduced for the page), its collision
// geometry (what every distance is measured on) a layer to tick on. Planar robots are
// drawn in their plane (seen from above). tests/test_replay.py reads the placements back from the scene graph and
// compares them with Pinocchio's.
(function () {
  "use strict";
  const replay = (window.redbenchReplay = { current: null });

  // ---- 4 × 4 rigid transforms, row-major arrays of 16 doubles ----
  function multiply(a, b) {
    const out = new Array(16).fill(0);
    for (let i = 0; i < 4; i++) {
      for (let j = 0; j < 4; j++) {
        let sum = 0;
        for (let k = 0; k < 4; k++) sum += a[4 * i + k] * b[4 * k + j];
        out[4 * i + j] = sum;
      }
    }
    return out;
  }
  function fromPlacement(p) { // {R: 9 row-major, p: 3}
    const R = p.R, t = p.p;
    return [R[0], R[1], R[2], t[0], R[3], R[4], R[5], t[1], R[6], R[7], R[8], t[2], 0, 0, 0, 1];
  }
  function jointMotion(joint, value) { // a revolute joint turns about its axis (Rodrigues), a prismatic one slides
    const [x, y, z] = joint.axis;
    if (joint.kind === "P") return [1, 0, 0, x * value, 0, 1, 0, y * value, 0, 0, 1, z * value, 0, 0, 0, 1];
    const c = Math.cos(value), s = Math.sin(value), v = 1 - c;
    return [c + x * x * v, x * y * v - z * s, x * z * v + y * s, 0,
      y * x * v + z * s, c + y * y * v, y * z * v - x * s, 0,
      z * x * v - y * s, z * y * v + x * s, c + z * z * v, 0, 0, 0, 0, 1];
  }
  // world placement of every joint (index 0: the world) at configuration q (an array of nq values)
  function jointPlacements(model, q) {
    const out = [[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]];
    for (const joint of model.joints) {
      out.push(multiply(multiply(out[joint.parent], fromPlacement(joint.placement)), jointMotion(joint, q[joint.q])));
    }
    return out;
  }
  replay.jointPlacements = jointPlacements;

  function webglAvailable() {
    try {
      const canvas = document.createElement("canvas");
      return !!(window.WebGLRenderingContext && (canvas.getContext("webgl2") || canvas.getContext("webgl")));
    } catch (err) {
      return false;
    }
  }

  function shapeMesh(THREE, shape, material, planar) {
    let geometry, turn = false;
    if (shape.type === "capsule") {
      const radius = Math.max(shape.radius, planar ? 0.002 : 0.001); // a planar link is a segment: drawn 2 mm wide
      geometry = new THREE.CapsuleGeometry(radius, shape.length, 6, 16);
      turn = true;
    } else if (shape.type === "cylinder") {
      geometry = new THREE.CylinderGeometry(shape.radius, shape.radius, shape.length, 32);
      turn = true;
    } else if (shape.type === "sphere") {
      geometry = new THREE.SphereGeometry(shape.radius, 24, 16);
    } else if (shape.type === "box") {
      geometry = new THREE.BoxGeometry(shape.size[0], shape.size[1], shape.size[2]);
    } else {
      return null;
    }
    const mesh = new THREE.Mesh(geometry, material);
    if (turn) mesh.rotation.x = Math.PI / 2; // three.js draws capsules and cylinders along y, coal along z
    return mesh;
  }

  // a base64 string of little-endian numbers as a typed array (Uint16Array or Uint32Array)
  function decode(b64, Kind) {
    const bin = atob(b64);
    const bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    return new Kind(bytes.buffer);
  }
  // the visual meshes (data/visual/ID.js, replay_meshes.py) as three.js geometries, one per mesh: vertices
  // quantised to 16 bits over the mesh's box [lo, hi], drawn at lo + u (hi − lo) / 65535
  function visualGeometries(THREE, visual) {
    return visual.meshes.map((m) => {
      const quantised = decode(m.positions, Uint16Array);
      const positions = new Float32Array(quantised.length);
      for (let i = 0; i < quantised.length; i++) {
        const axis = i % 3;
        positions[i] = m.lo[axis] + quantised[i] * (m.hi[axis] - m.lo[axis]) / 65535;
      }
      const geometry = new THREE.BufferGeometry();
      geometry.setAttribute("position", new THREE.BufferAttribute(positions, 3));
      geometry.setIndex(new THREE.BufferAttribute(decode(m.indices, m.index_bytes === 4 ? Uint32Array : Uint16Array), 1));
      geometry.computeVertexNormals();
      return geometry;
    });
  }
  // a mesh colour from the model file, made visible on the white page (near-white drawn light grey)
  function visualColour(THREE, rgba) {
    const [r, g, b] = rgba || [0.7, 0.7, 0.7];
    const light = 0.299 * r + 0.587 * g + 0.114 * b;
    return light > 0.85 ? new THREE.Color(0.78, 0.78, 0.8) : new THREE.Color(r, g, b);
  }

  // the replay of ``entries`` ({tag, s}: decoded series; the second drawn as a ghost) of one scene's ``model``
  // in ``container``; ``onSample(k)`` is called whenever the shown sample changes (the plots' cursors);
  // ``visual`` the robot's visual meshes (or null: its collision geometry alone is drawn)
  replay.show = function (container, model, entries, onSample, visual) {
    replay.stop();
    const note = document.createElement("p");
    note.className = "replay-note";
    container.append(note);
    if (!model || !model.joints) {
      note.textContent = "No 3-D replay for this scene: " + ((model && model.reason) || "its robot was not described.");
      return null;
    }
    if (!window.THREE || !webglAvailable()) {
      note.textContent = "The 3-D replay needs WebGL, which this browser does not provide; the plots below are unaffected.";
      return null;
    }
    const THREE = window.THREE;
    const first = entries[0].s;
    const n = first.samples;
    const meshes = visual && visual.geometries.length ? visual : null;
    const drawnTriangles = meshes ? meshes.meshes.reduce((sum, m) => sum + m.triangles, 0) : 0;
    note.textContent = "3-D replay of the stored configurations: the robot " +
      (meshes ? `(its visual meshes from ${meshes.source}, ${drawnTriangles} triangles; tick "collision geometry" ` +
        "for what the distances are measured on)" : "(its collision geometry" +
        (model.visual_reason ? `; its visual meshes are not drawn: ${model.visual_reason}` : "") + ")") +
      ", the obstacles, the path (grey) and the task frame's trace (blue)" + (entries.length > 1 ? "; B as a ghost." : ".") +
      (model.planar ? " A planar robot, seen from above." : " Drag to turn the view, scroll to zoom.");
    const canvas = document.createElement("canvas");
    canvas.id = "replay-canvas";
    canvas.width = 720;
    canvas.height = 460;
    container.append(canvas);
    const controls = document.createElement("div");
    controls.className = "replay-controls";
    const play = document.createElement("button");
    play.type = "button";
    play.id = "replay-play";
    play.textContent = "play";
    const slider = document.createElement("input");
    slider.type = "range";
    slider.id = "replay-slider";
    slider.min = "0";
    slider.max = String(n - 1);
    slider.value = "0";
    const label = document.createElement("span");
    label.id = "replay-time";
    controls.append(play, slider, label);
    const toggles = {};
    if (meshes) {
      for (const [key, text, on] of [["visual", "visual meshes", true], ["collision", "collision geometry", false]]) {
        const box = document.createElement("input");
        box.type = "checkbox";
        box.id = `replay-${key}`;
        box.checked = on;
        const tag = document.createElement("label");
        tag.append(box, " " + text);
        controls.append(tag);
        toggles[key] = box;
      }
    }
    container.append(controls);

    const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
    renderer.setSize(canvas.width, canvas.height, false);
    renderer.setClearColor(0xffffff, 1);
    const scene = new THREE.Scene();
    // three.js r155+ uses physical light units: intensities about π times the legacy ones
    scene.add(new THREE.AmbientLight(0xffffff, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 2.2);
    sun.position.set(1, -1, 2);
    scene.add(sun);

    const robotGeometries = model.geometries.filter((g) => g.joint !== 0);
    const materials = [
      new THREE.MeshLambertMaterial({ color: 0x4a7fb5 }),
      new THREE.MeshLambertMaterial({ color: 0xe07020, transparent: true, opacity: 0.3, depthWrite: false }),
    ];
    const obstacleMaterial = new THREE.MeshLambertMaterial({ color: 0xb03030, transparent: true, opacity: 0.55 });
    const staticMaterial = new THREE.MeshLambertMaterial({ color: 0x808080 });
    for (const g of model.geometries.filter((g) => g.joint === 0)) {
      const group = new THREE.Group();
      group.matrixAutoUpdate = false;
      group.matrix.set(...fromPlacement(g.placement));
      const mesh = shapeMesh(THREE, g.shape, g.obstacle ? obstacleMaterial : staticMaterial, model.planar);
      if (mesh) group.add(mesh);
      group.name = g.name;
      scene.add(group);
    }
    // per cell drawn: one group per robot geometry (and per visual geometry), placed at every sample by
    // jointPlacements
    const visualShapes = meshes ? visualGeometries(THREE, meshes) : [];
    const ghostVisual = new THREE.MeshLambertMaterial({ color: 0xe07020, transparent: true, opacity: 0.3, depthWrite: false });
    const overlay = new THREE.MeshLambertMaterial({ color: 0x4a7fb5, transparent: true, opacity: 0.45, depthWrite: false });
    function placedGroup(name) {
      const group = new THREE.Group();
      group.matrixAutoUpdate = false;
      group.name = name;
      scene.add(group);
      return group;
    }
    const drawn = entries.slice(0, 2).map((entry, index) => {
      const groups = robotGeometries.map((g) => {
        const group = placedGroup(`${index}:${g.name}`);
        const mesh = shapeMesh(THREE, g.shape, meshes && index === 0 ? overlay : materials[index], model.planar);
        if (mesh) group.add(mesh);
        return group;
      });
      const visualGroups = (meshes ? meshes.geometries : []).map((g) => {
        const group = placedGroup(`${index}:visual:${g.name}`);
        const material = index === 0 ? new THREE.MeshLambertMaterial({ color: visualColour(THREE, g.color) }) : ghostVisual;
        const mesh = "mesh" in g ? new THREE.Mesh(visualShapes[g.mesh], material) : shapeMesh(THREE, g.shape, material, false);
        if (mesh) group.add(mesh);
        return group;
      });
      const J = entry.s.joints;
      const configuration = (k) => Array.from(entry.s.q.subarray(J * k, J * (k + 1)));
      return { entry, groups, visualGroups, configuration };
    });
    function showLayers() {
      const visualOn = !meshes || toggles.visual.checked, collisionOn = !meshes || toggles.collision.checked;
      for (const d of drawn) {
        for (const group of d.groups) group.visible = collisionOn;
        for (const group of d.visualGroups) group.visible = visualOn;
      }
    }
    showLayers();
    for (const box of Object.values(toggles)) box.addEventListener("change", () => { showLayers(); draw(); });
    const pathPoints = [], tracePoints = [];
    for (let k = 0; k < n; k++) {
      pathPoints.push(new THREE.Vector3(first.target[3 * k], first.target[3 * k + 1], first.target[3 * k + 2]));
      tracePoints.push(new THREE.Vector3(first.end_point[3 * k], first.end_point[3 * k + 1], first.end_point[3 * k + 2]));
    }
    scene.add(new THREE.Line(new THREE.BufferGeometry().setFromPoints(pathPoints),
      new THREE.LineBasicMaterial({ color: 0x999999 })));
    const trace = new THREE.Line(new THREE.BufferGeometry().setFromPoints(tracePoints),
      new THREE.LineBasicMaterial({ color: 0x1f77b4 }));
    scene.add(trace);

    function place(k) {
      for (const d of drawn) {
        const joints = jointPlacements(model, d.configuration(k));
        robotGeometries.forEach((g, i) => {
          d.groups[i].matrix.set(...multiply(joints[g.joint], fromPlacement(g.placement)));
        });
        (meshes ? meshes.geometries : []).forEach((g, i) => {
          d.visualGroups[i].matrix.set(...multiply(joints[g.joint], fromPlacement(g.placement)));
        });
      }
      trace.geometry.setDrawRange(0, k + 1);
      scene.updateMatrixWorld(true);
    }

    // the view: everything at sample 0 fits; planar robots from above (orthographic), others in perspective
    place(0);
    const box = new THREE.Box3().setFromObject(scene);
    const centre = box.getCenter(new THREE.Vector3());
    const size = Math.max(box.getSize(new THREE.Vector3()).length(), 1e-3);
    const aspect = canvas.width / canvas.height;
    let camera, azimuth = -0.9, elevation = 0.45, distance = 1.6 * size;
    if (model.planar) {
      const half = 0.6 * size;
      camera = new THREE.OrthographicCamera(-half * aspect, half * aspect, half, -half, -10 * size, 10 * size);
      camera.position.set(centre.x, centre.y, centre.z + size);
      camera.up.set(0, 1, 0);
      camera.lookAt(centre);
    } else {
      camera = new THREE.PerspectiveCamera(40, aspect, size / 100, size * 100);
      camera.up.set(0, 0, 1);
    }
    function aim() {
      if (model.planar) return;
      camera.position.set(centre.x + distance * Math.cos(elevation) * Math.cos(azimuth),
        centre.y + distance * Math.cos(elevation) * Math.sin(azimuth), centre.z + distance * Math.sin(elevation));
      camera.lookAt(centre);
    }
    aim();
    let k = 0, playing = false, last = null, frame = null;
    function draw() {
      renderer.render(scene, camera);
    }
    function show(index) {
      k = Math.max(0, Math.min(n - 1, index));
      slider.value = String(k);
      label.textContent = `t = ${first.t[k].toFixed(3)} s (sample ${k} of ${n - 1})`;
      place(k);
      draw();
      if (onSample) onSample(k, first.t[k]);
    }
    function tick(now) {
      if (!playing) return;
      if (last === null) last = now;
      const elapsed = (now - last) / 1000;
      let next = k;
      while (next + 1 < n && first.t[next + 1] - first.t[k] <= elapsed) next += 1;
      if (next !== k) {
        last = now;
        show(next);
      }
      if (k >= n - 1) {
        playing = false;
        play.textContent = "play";
        return;
      }
      frame = requestAnimationFrame(tick);
    }
    play.addEventListener("click", () => {
      playing = !playing;
      play.textContent = playing ? "pause" : "play";
      if (playing) {
        if (k >= n - 1) show(0);
        last = null;
        frame = requestAnimationFrame(tick);
      }
    });
    slider.addEventListener("input", () => show(Number(slider.value)));
    let drag = null;
    canvas.addEventListener("pointerdown", (e) => { drag = [e.clientX, e.clientY]; });
    window.addEventListener("pointerup", () => { drag = null; });
    canvas.addEventListener("pointermove", (e) => {
      if (!drag || model.planar) return;
      azimuth -= (e.clientX - drag[0]) * 0.01;
      elevation = Math.max(-1.5, Math.min(1.5, elevation + (e.clientY - drag[1]) * 0.01));
      drag = [e.clientX, e.clientY];
      aim();
      draw();
    });
    canvas.addEventListener("wheel", (e) => {
      e.preventDefault();
      if (model.planar) {
        camera.zoom = Math.max(0.1, camera.zoom * (e.deltaY > 0 ? 0.9 : 1.1));
        camera.updateProjectionMatrix();
      } else {
        distance *= e.deltaY > 0 ? 1.1 : 0.9;
        aim();
      }
      draw();
    }, { passive: false });
    show(0);
    replay.current = {
      show, samples: n, cells: drawn.length,
      // world placements (row-major 4 × 4) of cell ``cell``'s robot collision geometries (``visual``: its visual
      // geometries) as the scene graph holds them
      placements(cell, which) {
        scene.updateMatrixWorld(true);
        const groups = which === "visual" ? drawn[cell].visualGroups : drawn[cell].groups;
        const described = which === "visual" ? meshes.geometries : robotGeometries;
        return groups.map((group, i) => {
          const e = group.matrixWorld.elements; // column-major
          return { name: described[i].name, visible: group.visible,
            matrix: [e[0], e[4], e[8], e[12], e[1], e[5], e[9], e[13], e[2], e[6], e[10], e[14], e[3], e[7], e[11], e[15]] };
        });
      },
      visual: meshes ? { geometries: meshes.geometries.length, triangles: drawnTriangles } : null,
      // the vertices (m, in its geometry's frame) the page draws for visual mesh ``index``
      visualVertices(index) { return Array.from(visualShapes[index].getAttribute("position").array); },
      stop() { playing = false; if (frame !== null) cancelAnimationFrame(frame); renderer.dispose(); },
    };
    return replay.current;
  };
  replay.stop = function () {
    if (replay.current) replay.current.stop();
    replay.current = null;
  };
})();
