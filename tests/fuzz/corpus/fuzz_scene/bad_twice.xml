<scene name="x" dim="2"><bounds min="0 0" max="1 1"/><bounds min="0 0" max="1 1"/></scene>
