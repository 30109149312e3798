window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var bad = imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); });
  var el = document.getElementById('img-check');
  el.setAttribute('data-total', String(imgs.length));
  el.setAttribute('data-failed', String(bad.length));
  el.setAttribute('data-ok', bad.length === 0 ? 'true' : 'false');
  el.textContent = bad.length === 0
    ? 'all ' + imgs.length + ' figures loaded'
    : bad.length + ' of ' + imgs.length + ' figures failed to load: ' +
      bad.map(function (i) { return i.getAttribute('src'); }).join(', ');
});
