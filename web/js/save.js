// Saving a file from the page: a temporary link clicked for the browser's own download.

export function saveUrl(url, name) {
  const link = document.createElement("a");
  link.href = url;
  link.download = name;
  document.body.append(link);
  link.click();
  link.remove();
}

export function saveBlob(blob, name) {
  const url = URL.createObjectURL(blob);
  saveUrl(url, name);
  // The click has handed the blob to the download by now; free it a little later, not at once.
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}
